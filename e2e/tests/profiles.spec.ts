import { expertStream, installEmulatedHeadset, setDrive, type ExpertStream } from './emulatedHands';
import { expect, saveScreenshot, test } from './fixtures';

// The operator flow on every headset profile IWER ships: enter VR with tracked hands, the expert's hand on the
// robot hand turns the gate green, recording starts, and the teleoperated steps record.
const PROFILES = ['oculusQuest1', 'metaQuest2', 'metaQuestPro', 'metaQuest3', 'metaVRGlasses'];
const FLAG = { ALIGNED: 1, RECORDING: 2 } as const;
let stream: ExpertStream | null = null;

test('these are all the headset profiles IWER ships', async ({ page }) => {
  await installEmulatedHeadset(page);
  await page.goto('/');
  const shipped = await page.evaluate(() => {
    const lib = (window as unknown as { IWER: Record<string, { supportedSessionModes?: string[] }> }).IWER;
    return Object.keys(lib).filter((k) => Array.isArray(lib[k]?.supportedSessionModes)).sort();
  });
  expect(shipped).toEqual([...PROFILES].sort());
});

// metaQuest3 is the profile operator.spec.ts and vr.spec.ts run the whole flow on already
for (const profile of PROFILES.filter((p) => p !== 'metaQuest3')) {
  test(`operator flow on ${profile}`, async ({ page }, testInfo) => {
    test.setTimeout(120_000);
    stream ??= expertStream(0);
    await installEmulatedHeadset(page, profile);
    await page.goto('/?task=valve&seed=0&time_limit=60');
    await expect(page.getByTestId('enter-vr')).toBeEnabled({ timeout: 60_000 });
    await expect.poll(() => page.evaluate(() => window.__vrdagger!.status()), { timeout: 60_000 }).toBe('connected');
    await page.getByTestId('enter-vr').click();
    await expect.poll(() => page.evaluate(() => window.__vrdagger!.xr()), { timeout: 60_000 }).toEqual({ supported: true, mode: 'immersive-vr', hands: 2 });
    await setDrive(page, { frames: stream.joints, index: 0, playing: false });
    await expect
      .poll(async () => {
        const t = await page.evaluate(() => window.__vrdagger!.teleop());
        return Boolean(t.flags & FLAG.ALIGNED) && Boolean(t.flags & FLAG.RECORDING) && t.input === 'hands';
      }, { timeout: 60_000, message: 'aligned and recording' })
      .toBe(true);
    await setDrive(page, { playing: true });
    await expect.poll(async () => (await page.evaluate(() => window.__vrdagger!.teleop())).recorded, { timeout: 60_000 }).toBeGreaterThan(5);
    await saveScreenshot(testInfo, `profile-${profile}`, await page.screenshot());
  });
}
