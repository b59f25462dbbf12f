import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { expect, pageState, saveScreenshot, test } from './fixtures';

// IWER (Meta's WebXR emulation runtime) stands in for a Quest 3 with tracked hands. Chromium has its own
// navigator.xr, hence forceInstall.
const iwer = readFileSync(createRequire(import.meta.url).resolve('iwer/build/iwer.min.js'), 'utf8');
const installQuest3 = `${iwer}
;(() => {
  const device = new IWER.XRDevice(IWER.metaQuest3);
  device.primaryInputMode = 'hand';
  device.installRuntime({ forceInstall: true });
  window.__iwerDevice = device;
})();`;

test('with an immersive-vr device the page offers Enter VR and enters a session with hands', async ({ page }, testInfo) => {
  await page.addInitScript({ content: installQuest3 });
  const xrChunk = page.waitForRequest((request) => /\/assets\/vrSession-[\w-]+\.js$/.test(request.url()));
  await page.goto('/operator');
  await xrChunk; // the XR code is fetched only now that immersive-vr is supported

  const enter = page.getByTestId('enter-vr');
  await expect(enter).toBeEnabled();
  await expect(page.getByTestId('vr-unavailable')).toHaveCount(0);
  await expect.poll(async () => (await pageState(page))?.status).toBe('connected');

  await enter.click();
  await expect
    .poll(() => page.evaluate(() => window.__vrdagger!.xr()), { message: 'immersive-vr session with two hands' })
    .toEqual({ supported: true, mode: 'immersive-vr', hands: 2 });
  await expect(page.getByTestId('vr-presenting')).toContainText('immersive-vr');

  // The scene keeps following the simulation while presenting.
  const before = await page.evaluate(() => window.__vrdagger!.nodePose('hand'));
  await page.waitForTimeout(500);
  const after = await page.evaluate(() => window.__vrdagger!.nodePose('hand'));
  expect(after).not.toEqual(before);
  await saveScreenshot(testInfo, 'vr-session', await page.screenshot());
});
