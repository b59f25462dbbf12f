/** The roles in rising order, as the server has them (vrdagger.data.models.ROLES): each may do what those before it may. */
export const ROLES = ['operator', 'manager', 'admin'] as const;
export type Role = (typeof ROLES)[number];

/** Whether a user of `role` may open what `needed` may (hides views the API would refuse with 403 anyway). */
export function canSee(role: string | undefined | null, needed: Role): boolean {
  const have = ROLES.indexOf(role as Role);
  return have >= 0 && have >= ROLES.indexOf(needed);
}
