/**
 * Signing the browser in for e2e specs. The server's first admin is `e2e-admin` with the run's random
 * E2E_ADMIN_PASSWORD (playwright.config.ts); other roles are added through the admin's /api/users.
 *
 *   await signIn(context);               // the context's pages and context.request are the admin
 *   await signIn(context, 'operator');   // a fresh operator (name and password returned)
 */
import { request as playwrightRequest, type APIRequestContext, type BrowserContext } from '@playwright/test';

export type Role = 'operator' | 'manager' | 'admin';

export interface Account {
  name: string;
  password: string;
  role: Role;
}

export const ADMIN: Account = { name: 'e2e-admin', password: process.env.E2E_ADMIN_PASSWORD ?? '', role: 'admin' };

function baseURL(): string {
  return `http://127.0.0.1:${process.env.E2E_PORT}`;
}

/** A request context that is the admin by bearer token (no cookies, so no CSRF header needed). */
export async function adminApi(): Promise<APIRequestContext> {
  const anonymous = await playwrightRequest.newContext({ baseURL: baseURL() });
  const answer = await anonymous.post('/api/auth/tokens', { data: { name: ADMIN.name, password: ADMIN.password } });
  if (!answer.ok()) throw new Error(`the e2e admin cannot sign in: ${answer.status()} ${await answer.text()}`);
  const { token } = (await answer.json()) as { token: string };
  await anonymous.dispose();
  return playwrightRequest.newContext({ baseURL: baseURL(), extraHTTPHeaders: { Authorization: `Bearer ${token}` } });
}

let accounts = 0;

/** A new account of `role`, made by the admin (the admin itself for 'admin'). */
export async function newAccount(role: Role): Promise<Account> {
  if (role === 'admin') return ADMIN;
  const account: Account = { name: `e2e-${role}-${Date.now()}-${accounts++}`, password: `pw-${Math.random().toString(36).slice(2)}-x`, role };
  const api = await adminApi();
  const answer = await api.post('/api/users', { data: account });
  await api.dispose();
  if (answer.status() !== 201) throw new Error(`cannot add ${role}: ${answer.status()} ${await answer.text()}`);
  return account;
}

/** Log `context` in (a cookie session, as the login view does) as a user of `role`; returns the account. */
export async function signIn(context: BrowserContext, role: Role = 'admin'): Promise<Account> {
  const account = await newAccount(role);
  const answer = await context.request.post('/api/auth/login', { data: { name: account.name, password: account.password } });
  if (!answer.ok()) throw new Error(`login as ${account.name} failed: ${answer.status()} ${await answer.text()}`);
  return account;
}
