import type { Page } from '@playwright/test';
import { expect, test } from './fixtures';
import { newAccount, signIn, type Account } from './login';

// Every test here starts signed out and signs in the way a person does: through the login view.
test.use({ signInAs: null });

async function logInThroughThePage(page: Page, account: Pick<Account, 'name' | 'password'>): Promise<void> {
  await page.goto('/');
  await expect(page.getByTestId('login-view')).toBeVisible();
  await page.getByLabel('Name').fill(account.name);
  await page.getByLabel('Password').fill(account.password);
  await page.getByRole('button', { name: 'Sign in', exact: true }).click();
}

test('an operator logs in through the login view and sees who is signed in', async ({ page }) => {
  const operator = await newAccount('operator');
  await logInThroughThePage(page, operator);
  await expect(page.getByTestId('signed-in-as')).toHaveText(`${operator.name} (operator)`);
  await expect(page.getByTestId('login-view')).toHaveCount(0);
});

test('a wrong password says so, and signs nobody in', async ({ page }) => {
  const operator = await newAccount('operator');
  await logInThroughThePage(page, { name: operator.name, password: 'not-the-password' });
  await expect(page.getByTestId('login-error')).toContainText('wrong user name or password');
  await expect(page.getByTestId('login-view')).toBeVisible();
  expect((await page.request.get('/api/auth/me')).status()).toBe(401);
});

test('a headset pairs with the 6-digit code the laptop shows, and the laptop signs it out again', async ({ page, browser }) => {
  const operator = await newAccount('operator');
  await logInThroughThePage(page, operator);
  await page.getByRole('button', { name: 'Pair a headset…' }).click();
  await page.getByRole('button', { name: 'Pair a headset', exact: true }).click();
  const code = (await page.getByTestId('pairing-code').textContent()) ?? '';
  expect(code).toMatch(/^[0-9]{6}$/);

  const headset = await browser.newContext({ baseURL: test.info().project.use.baseURL });
  const headsetPage = await headset.newPage();
  await headsetPage.goto('/');
  await headsetPage.getByRole('button', { name: 'In a headset? Sign in with a pairing code' }).click();
  await headsetPage.getByLabel('Pairing code').fill(code);
  await headsetPage.getByRole('button', { name: 'Pair' }).click();
  await expect(headsetPage.getByTestId('signed-in-as')).toHaveText(`${operator.name} (operator)`);
  await expect(page.getByTestId('pairing-state')).toHaveAttribute('data-state', 'paired');

  await page.getByRole('button', { name: 'Sign the headset out' }).click();
  await expect(page.getByTestId('pairing-state')).toHaveAttribute('data-state', 'revoked');
  expect((await headset.request.get('/api/auth/me')).status()).toBe(401);
  await headsetPage.reload();
  await expect(headsetPage.getByTestId('login-view')).toBeVisible();
  await headset.close();
});

test("an operator cannot open the manager's dashboard, and the API refuses them too", async ({ page, context }) => {
  const operator = await signIn(context, 'operator');
  await page.goto('/dashboard');
  await expect(page.getByTestId('signed-in-as')).toHaveText(`${operator.name} (operator)`);
  await expect(page.getByTestId('forbidden-view')).toContainText('for managers');
  expect((await page.request.get('/api/evaluations/table?task=valve')).status()).toBe(403);
  expect((await page.request.get('/api/collection-times?task=valve')).status()).toBe(403);
  const csrf = (await context.cookies()).find((cookie) => cookie.name === 'vrdagger_csrf')?.value ?? '';
  const round = await page.request.post('/api/rounds', { data: { task: 'valve' }, headers: { 'X-CSRF-Token': csrf } });
  expect(round.status()).toBe(403);
  expect((await round.json()).detail).toContain('manager');
});

test('a session that ends while the page is open brings back the login view with a message', async ({ page, context }) => {
  await signIn(context, 'operator');
  await page.goto('/');
  await expect(page.getByTestId('signed-in-as')).toBeVisible();
  const csrf = (await context.cookies()).find((cookie) => cookie.name === 'vrdagger_csrf')?.value ?? '';
  expect((await context.request.post('/api/auth/logout', { headers: { 'X-CSRF-Token': csrf } })).status()).toBe(204);
  await page.getByRole('button', { name: 'Pair a headset…' }).click();
  await page.getByRole('button', { name: 'Pair a headset', exact: true }).click(); // a request on the ended session
  await expect(page.getByTestId('login-notice')).toContainText('session expired');
});
