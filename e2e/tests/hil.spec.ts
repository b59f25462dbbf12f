import type { Page } from '@playwright/test';
import { expect, saveScreenshot, test } from './fixtures';
import { correctionsOf, sharedRound, shownItem } from './rounds';

// HIL inspection: the whole failed rollout (the tiny failing Drawer policy, rolled out by the server's worker)
// with a scrubber; the operator takes over at the step scrubbed to, with the desktop hand.
const FLAG = { ALIGNED: 1, DONE: 32 } as const;
const WRIST = 'hand/right_hand_base';
const SCRUBBED = 60;
const teleop = (page: Page) => page.evaluate(() => window.__vrdagger!.teleop());

test('HIL: scrub the whole rollout, take over at the scrubbed step, the correction records from there', async ({ page }, testInfo) => {
  test.setTimeout(240_000);
  const round = await sharedRound('hil');
  const [item] = await round.ready();
  expect(item.rollout?.video_url, 'the whole rollout\'s video').toBeTruthy();
  await page.goto(`/review/${round.id}?desktop=1`);
  await expect.poll(() => shownItem(page), { timeout: 60_000 }).toBe(item.episode_id);
  await expect(page.getByTestId('hil-video')).toHaveAttribute('src', item.rollout!.video_url!);
  await expect.poll(() => page.evaluate(() => window.__vrdagger!.playback().nSteps), { timeout: 30_000 }).toBe(item.n_steps);

  // scrub: the scene shows the rollout at that step
  await page.getByTestId('scrubber').fill(String(SCRUBBED));
  await expect(page.getByTestId('scrub-step')).toContainText(`step ${SCRUBBED} /`);
  const track = (await (await round.api.get(item.rollout!.poses_url!)).json()) as { bodies: string[]; poses: number[][][] };
  const want = track.poses[SCRUBBED][track.bodies.indexOf(WRIST)];
  await expect
    .poll(async () => {
      const node = (await page.evaluate((w) => window.__vrdagger!.nodePose(w), WRIST))!;
      return Math.hypot(node[0] - want[0], node[1] - want[1], node[2] - want[2]);
    }, { timeout: 30_000 })
    .toBeLessThan(1e-3);
  await saveScreenshot(testInfo, 'hil-scrubbed', await page.screenshot());

  await page.getByTestId('take-over-here').click();
  await expect.poll(async () => (await teleop(page)).states, { timeout: 30_000 }).toBeGreaterThan(0);
  // the session was restored to the rollout's recorded state at that step: the robot hand is where the scrubber showed it
  const ghost = (await page.evaluate((w) => window.__vrdagger!.pose(w), WRIST))!;
  expect(Math.hypot(ghost[0] - want[0], ghost[1] - want[1], ghost[2] - want[2])).toBeLessThan(1e-3);
  await page.getByTestId('drive-keyboard').check();
  await expect.poll(async () => Boolean((await teleop(page)).flags & FLAG.ALIGNED), { timeout: 60_000 }).toBe(true);
  await saveScreenshot(testInfo, 'hil-takeover', await page.screenshot());
  await expect.poll(async () => (await teleop(page)).flags & FLAG.DONE, { timeout: 60_000 }).toBeTruthy();

  await expect.poll(async () => (await correctionsOf(round.api, item.episode_id))[0]?.status, { timeout: 30_000 }).toBe('finalised');
  const [correction] = await correctionsOf(round.api, item.episode_id);
  expect(correction).toMatchObject({ kind: 'hil_correction', round_id: round.id, takeover_step: SCRUBBED });
  await round.api.dispose();
});
