import type { ReactNode } from 'react';
import { useAuth } from './authStore';
import { canSee, type Role } from './roles';

/** A view for `role` and above; others get a message saying so (the API refuses them with 403 anyway). */
export function RequireRole({ role, children }: { role: Role; children: ReactNode }) {
  const have = useAuth((s) => s.user?.role);
  if (canSee(have, role)) return <>{children}</>;
  return (
    <main className="view-page" data-testid="forbidden-view">
      <h1>Not for your role</h1>
      <p>
        This view is for {role}s; you are signed in as {have ?? 'nobody'}. <a href="/">Home</a>
      </p>
    </main>
  );
}
