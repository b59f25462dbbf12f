import { expect, pageState, saveScreenshot, test } from './fixtures';
import { pixelStats } from './pixels';

test('headless chromium has WebGL2', async ({ page }) => {
  await page.goto('/api/health');
  const renderer = await page.evaluate(() => {
    const gl = document.createElement('canvas').getContext('webgl2');
    return gl ? String(gl.getParameter(gl.RENDERER)) : null;
  });
  expect(renderer, 'WebGL2 context').not.toBeNull();
});

test('the tabletop scene loads, renders and moves', async ({ page }, testInfo) => {
  const consoleErrors: string[] = [];
  page.on('console', (msg) => {
    if (msg.type() === 'error') consoleErrors.push(msg.text());
  });
  page.on('pageerror', (err) => consoleErrors.push(String(err)));

  await test.step('open the page', () => page.goto('/operator'));
  // On failure the received object (status, lastError...) says what the page is waiting for.
  await test.step('wait for the scene', () =>
    expect
      .poll(async () => {
        const s = await pageState(page);
        return s && { ...s, hasBodies: s.bodies.length > 0, posesArriving: s.simTime > 0 };
      }, { message: 'scene connected, bodies known, GLB loaded, poses arriving' })
      .toMatchObject({ status: 'connected', hasBodies: true, sceneLoaded: true, posesArriving: true, lastError: null }));

  const state = (await pageState(page))!;
  expect(state.bodies).toContain('hand');
  await expect(page.getByTestId('status')).toHaveText('connected');
  await expect(page.getByTestId('scene-id')).toHaveText('tabletop');
  await expect(page.getByTestId('bodies')).toHaveText(String(state.bodies.length));
  await expect(page.getByTestId('latency')).toHaveText(/\d+(\.\d+)? ms/);
  await expect(page.getByTestId('vr-unavailable')).toContainText('desktop mode');

  // Let the camera settle on the framed scene, then look at what is drawn.
  await page.waitForTimeout(500);
  // The canvas alone (overlay hidden), clipped from one page capture: a locator screenshot waits for
  // stable frames, which takes seconds at software-rendering frame rates.
  const box = await page.locator('canvas').first().boundingBox();
  expect(box, 'canvas on the page').not.toBeNull();
  const shot = await test.step('screenshot the canvas', () =>
    page.screenshot({ clip: box!, style: '.overlay { visibility: hidden; }' }));
  await saveScreenshot(testInfo, 'tabletop', shot);
  await test.step('screenshot the page', async () =>
    saveScreenshot(testInfo, 'tabletop-page', await page.screenshot()));
  const stats = pixelStats(shot);
  testInfo.annotations.push({ type: 'pixels', description: JSON.stringify(stats) });
  expect(stats.width).toBeGreaterThan(100);
  expect(stats.distinctColours, 'distinct colours in the canvas').toBeGreaterThan(40);
  expect(stats.lumaStdDev, 'luma standard deviation in the canvas').toBeGreaterThan(8);

  // Some body moves: its received pose and the transform applied to its node change within 0.5 s.
  const sample = () =>
    page.evaluate(() => {
      const h = window.__vrdagger!;
      return Object.fromEntries(h.bodies().map((b) => [b, { pose: h.pose(b), node: h.nodePose(b) }]));
    });
  const before = await sample();
  const t0 = state.simTime;
  await page.waitForTimeout(500);
  const after = await sample();
  const differs = (a: number[] | null, b: number[] | null) =>
    a !== null && b !== null && a.some((v, i) => Math.abs(v - b[i]) > 1e-5);
  const moved = Object.keys(after).filter((b) => differs(before[b]?.pose ?? null, after[b].pose));
  const nodesMoved = Object.keys(after).filter((b) => differs(before[b]?.node ?? null, after[b].node));
  testInfo.annotations.push({ type: 'moved', description: moved.join(', ') });
  expect(moved.length, 'bodies whose pose changed in 0.5 s').toBeGreaterThan(0);
  expect(moved, 'the scripted hand moves').toContain('hand');
  expect(nodesMoved, 'scene nodes follow the poses').toContain('hand');
  expect((await pageState(page))!.simTime).toBeGreaterThan(t0);
  expect(consoleErrors).toEqual([]);
});

test('an unknown scene shows a message, not a blank page', async ({ page }, testInfo) => {
  await page.goto('/?scene=nope');
  const message = page.getByTestId('fatal-error');
  await expect(message).toBeVisible();
  await expect(message).toContainText(/nope|unknown scene/i);
  await saveScreenshot(testInfo, 'unknown-scene', await page.screenshot());
  expect((await pageState(page))!.status).toBe('failed');
});
