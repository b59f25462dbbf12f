import type { Page, WebSocketRoute } from '@playwright/test';
import { expect, pageState, test } from './fixtures';

// Playwright sits between the page and the real backend as a transparent websocket proxy, so a test can
// inject a bad frame towards the server or drop the connection under the page.

async function waitConnected(page: Page): Promise<void> {
  await expect
    .poll(async () => {
      const s = await pageState(page);
      return s && { status: s.status, lastError: s.lastError, posesArriving: s.simTime > 0 };
    })
    .toEqual({ status: 'connected', lastError: null, posesArriving: true });
}

test('a server ERROR frame shows in the status panel and the session goes on', async ({ page }) => {
  let server: WebSocketRoute | undefined;
  await page.routeWebSocket(/\/ws\/sessions\//, (ws) => {
    server = ws.connectToServer();
  });
  await page.goto('/operator');
  await waitConnected(page);

  server!.send('this is not a binary frame'); // the server answers with ERROR 400
  await expect(page.getByTestId('last-error')).toContainText('server error 400');
  const t0 = (await pageState(page))!.simTime;
  await expect.poll(async () => (await pageState(page))!.simTime).toBeGreaterThan(t0 + 0.2);
  expect((await pageState(page))!.status).toBe('connected');
});

test('a dropped socket reconnects to the same session without creating another', async ({ page }) => {
  const sockets: WebSocketRoute[] = [];
  let sessionsCreated = 0;
  page.on('request', (request) => {
    if (request.method() === 'POST' && new URL(request.url()).pathname === '/api/sessions') sessionsCreated++;
  });
  await page.routeWebSocket(/\/ws\/sessions\//, (ws) => {
    ws.connectToServer();
    sockets.push(ws);
  });
  await page.goto('/operator');
  await waitConnected(page);
  expect(sockets).toHaveLength(1);

  await sockets[0].close({ code: 1012, reason: 'dropped by the test' });
  await expect.poll(() => sockets.length, { message: 'a second socket' }).toBe(2);
  await expect.poll(async () => (await pageState(page))!.status).toBe('connected');
  expect(sockets[1].url()).toBe(sockets[0].url());
  expect(sessionsCreated).toBe(1);
  const t0 = (await pageState(page))!.simTime;
  await expect.poll(async () => (await pageState(page))!.simTime).toBeGreaterThan(t0);
});
