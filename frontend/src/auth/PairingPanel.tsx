import { useEffect, useState } from 'react';
import { pairingState, revokePairing, startPairing, type Pairing } from './account';

type Shown = { pairing: Pairing; state: 'waiting' | 'paired' | 'expired' | 'revoked' };

/** On the laptop: a code for the headset, its countdown, whether the headset used it, and a way to revoke it. */
export function PairingPanel() {
  const [shown, setShown] = useState<Shown | null>(null);
  const [error, setError] = useState<string | null>(null);
  const [now, setNow] = useState(() => Date.now());

  useEffect(() => {
    if (!shown || shown.state !== 'waiting') return;
    const timer = setInterval(async () => {
      setNow(Date.now());
      try {
        const state = await pairingState(shown.pairing.id);
        setShown((current) => (current && current.pairing.id === shown.pairing.id ? { ...current, state } : current));
      } catch (failure) {
        setError(String(failure));
      }
    }, 1000);
    return () => clearInterval(timer);
  }, [shown]);

  async function start() {
    setError(null);
    try {
      setShown({ pairing: await startPairing(), state: 'waiting' });
      setNow(Date.now());
    } catch (failure) {
      setError(String(failure));
    }
  }

  async function revoke() {
    if (!shown) return;
    try {
      await revokePairing(shown.pairing.id);
      setShown({ ...shown, state: 'revoked' });
    } catch (failure) {
      setError(String(failure));
    }
  }

  const secondsLeft = shown ? Math.max(0, Math.round((shown.pairing.expiresAt.getTime() - now) / 1000)) : 0;
  return (
    <section className="pairing-panel" data-testid="pairing-panel">
      {shown === null || shown.state === 'revoked' || shown.state === 'expired' ? (
        <button type="button" onClick={start}>
          Pair a headset
        </button>
      ) : null}
      {shown && (
        <p data-testid="pairing-state" data-state={shown.state}>
          {shown.state === 'waiting' && (
            <>
              In the headset, choose “Sign in with a pairing code” and type{' '}
              <strong data-testid="pairing-code">{shown.pairing.code}</strong> ({secondsLeft} s left)
            </>
          )}
          {shown.state === 'paired' && <>The headset is signed in.</>}
          {shown.state === 'expired' && <>The code expired.</>}
          {shown.state === 'revoked' && <>Revoked: the headset is signed out.</>}
        </p>
      )}
      {shown && (shown.state === 'waiting' || shown.state === 'paired') && (
        <button type="button" onClick={revoke}>
          {shown.state === 'paired' ? 'Sign the headset out' : 'Cancel the code'}
        </button>
      )}
      {error && <p role="alert">{error}</p>}
    </section>
  );
}
