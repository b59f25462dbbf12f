// The web benchmark's browser half (benchmarks/web_bench.py): signed in as the admin, N fresh loads of the operator
// page (navigation -> the scene GLB first drawn) and of the dashboard (navigation -> its stream live and its loss
// chart drawn), and the scripts each view and the home view fetched.
//   node web_timings.mjs BASE_URL RUNS OPERATOR_PATH DASHBOARD_PATH   (ADMIN_NAME, ADMIN_PASSWORD in the environment)
// -> JSON on stdout. performance.now() in the page counts from the navigation start.
import { chromium } from '@playwright/test';

const [base, runs = '5', operatorPath = '/?task=valve', dashboardPath = '/dashboard'] = process.argv.slice(2);
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM_PATH ?? '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});

// one sign-in (the server rate-limits logins); each visit is a fresh context (empty cache) with its cookies
const signIn = await browser.newContext();
const login = await signIn.request.post(`${base}/api/auth/login`, { data: { name: process.env.ADMIN_NAME, password: process.env.ADMIN_PASSWORD } });
if (!login.ok()) throw new Error(`sign-in failed: ${login.status()} ${await login.text()}`);
const storageState = await signIn.storageState();
await signIn.close();

async function visit(path, ready) {
  const context = await browser.newContext({ viewport: { width: 960, height: 600 }, storageState });
  const page = await context.newPage();
  const scripts = [];
  page.on('request', (r) => {
    if (r.resourceType() === 'script') scripts.push(new URL(r.url()).pathname);
  });
  await page.goto(`${base}${path}`);
  const ms = ready ? await (await page.waitForFunction(ready, null, { timeout: 60_000 })).jsonValue() : null;
  await context.close();
  return { ms, scripts };
}

const sceneVisible = () => window.__vrdagger?.sceneVisibleAt() ?? null;
const dashboardReady = () =>
  document.querySelector('[data-testid="stream-status"]')?.getAttribute('data-status') === 'live' &&
  document.querySelector('[data-testid="chart-loss"] canvas') ? performance.now() : null;
const homeReady = () => (document.querySelector('[data-testid="home"]') ? performance.now() : null);

const out = { operator: [], dashboard: [], home: await visit('/', homeReady) };
for (let i = 0; i < Number(runs); i++) {
  out.operator.push(await visit(operatorPath, sceneVisible));
  out.dashboard.push(await visit(dashboardPath, dashboardReady));
}
await browser.close();
console.log(JSON.stringify(out));
