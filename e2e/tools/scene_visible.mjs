// Time from navigation to the scene drawn, over N fresh loads: `node scene_visible.mjs URL N` -> JSON on stdout.
// performance.now() in the page counts from the navigation start; the page records when the GLB scene is first drawn.
import { chromium } from '@playwright/test';

const [url, runs = '5'] = process.argv.slice(2);
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM_PATH ?? '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
const times = [];
for (let i = 0; i < Number(runs); i++) {
  const context = await browser.newContext({ viewport: { width: 960, height: 600 } });
  const page = await context.newPage();
  await page.goto(url);
  await page.waitForFunction(() => window.__vrdagger?.sceneVisibleAt() != null, null, { timeout: 60_000 });
  times.push(await page.evaluate(() => window.__vrdagger.sceneVisibleAt()));
  await context.close();
}
await browser.close();
console.log(JSON.stringify(times));
