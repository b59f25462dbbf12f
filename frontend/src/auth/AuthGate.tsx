import { useEffect, useState, type ReactNode } from 'react';
import { signOut, loadCurrentUser } from './account';
import { useAuth } from './authStore';
import { LoginView } from './LoginView';
import { PairingPanel } from './PairingPanel';
import './auth.css';

/** The page behind a sign-in: the login view until someone is signed in, then an account bar above the views. */
export function AuthGate({ children }: { children: ReactNode }) {
  const status = useAuth((s) => s.status);
  const user = useAuth((s) => s.user);
  const message = useAuth((s) => s.message);
  const [pairing, setPairing] = useState(false);

  useEffect(() => {
    void loadCurrentUser();
  }, []);

  if (status === 'loading') return <p className="auth-loading">Checking your session…</p>;
  if (status === 'signed-out' || user === null) return <LoginView message={message} />;
  return (
    <>
      <nav className="account-bar" data-testid="account-bar">
        <span data-testid="signed-in-as" data-role={user.role}>
          {user.name} ({user.role})
        </span>
        <button type="button" onClick={() => setPairing(!pairing)}>
          {pairing ? 'Close pairing' : 'Pair a headset…'}
        </button>
        <button type="button" onClick={() => void signOut()}>
          Sign out
        </button>
      </nav>
      {pairing && <PairingPanel />}
      {children}
    </>
  );
}
