import { useState, type FormEvent } from 'react';
import { claimPairingCode, signIn } from './account';

/** Sign in: name and password on a laptop, or (in a headset, where typing is slow) the 6-digit pairing code. */
export function LoginView({ message }: { message: string | null }) {
  const [mode, setMode] = useState<'password' | 'code'>('password');
  const [name, setName] = useState('');
  const [password, setPassword] = useState('');
  const [code, setCode] = useState('');
  const [error, setError] = useState<string | null>(null);
  const [busy, setBusy] = useState(false);

  async function submit(event: FormEvent) {
    event.preventDefault();
    setBusy(true);
    setError(null);
    try {
      setError(mode === 'password' ? await signIn(name, password) : await claimPairingCode(code));
    } catch (failure) {
      setError(`cannot reach the server: ${String(failure)}`);
    } finally {
      setBusy(false);
    }
  }

  return (
    <main className="login-view" data-testid="login-view">
      <h1>vrdagger</h1>
      {message && (
        <p role="status" data-testid="login-notice">
          {message}
        </p>
      )}
      <form onSubmit={submit} aria-label={mode === 'password' ? 'Sign in' : 'Pair this headset'}>
        {mode === 'password' ? (
          <>
            <label>
              Name <input name="name" autoComplete="username" value={name} onChange={(e) => setName(e.target.value)} required />
            </label>
            <label>
              Password{' '}
              <input
                name="password"
                type="password"
                autoComplete="current-password"
                value={password}
                onChange={(e) => setPassword(e.target.value)}
                required
              />
            </label>
          </>
        ) : (
          <label>
            Pairing code{' '}
            <input
              name="code"
              inputMode="numeric"
              pattern="[0-9]{6}"
              maxLength={6}
              value={code}
              onChange={(e) => setCode(e.target.value.replace(/\D/g, ''))}
              required
            />
          </label>
        )}
        <button type="submit" disabled={busy}>
          {mode === 'password' ? 'Sign in' : 'Pair'}
        </button>
        {error && (
          <p role="alert" data-testid="login-error">
            {error}
          </p>
        )}
      </form>
      <button type="button" className="link" onClick={() => { setMode(mode === 'password' ? 'code' : 'password'); setError(null); }}>
        {mode === 'password' ? 'In a headset? Sign in with a pairing code' : 'Sign in with a password'}
      </button>
    </main>
  );
}
