import { StrictMode } from 'react';
import { createRoot } from 'react-dom/client';
import { AuthGate } from './auth/AuthGate';
import { installDebugHandle } from './debug/debugHandle';
import { AppRouter } from './router/AppRouter';
import './styles.css';

installDebugHandle();

createRoot(document.getElementById('root')!).render(
  <StrictMode>
    <AuthGate>
      <AppRouter />
    </AuthGate>
  </StrictMode>,
);
