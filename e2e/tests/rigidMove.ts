/** Rigid motions of MuJoCo-frame poses [px, py, pz, qw, qx, qy, qz] (the e2e hand streams and the pose tracks). */
type Quat = [number, number, number, number]; // w, x, y, z

function multiply(a: Quat, b: Quat): Quat {
  const [aw, ax, ay, az] = a;
  const [bw, bx, by, bz] = b;
  return [aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw];
}

const conjugate = ([w, x, y, z]: Quat): Quat => [w, -x, -y, -z];

function rotate(q: Quat, v: number[]): number[] {
  const [, x, y, z] = multiply(multiply(q, [0, v[0], v[1], v[2]]), conjugate(q));
  return [x, y, z];
}

/**
 * Move a hand's joints rigidly so that a body pose `from` lands on `to`: each joint keeps its pose relative to
 * the body (the operator's hand put on the ghost the way it sat on the robot hand at the start).
 */
export function moveRigidly(joints: number[][], from: number[], to: number[]): number[][] {
  const turn = multiply(to.slice(3, 7) as Quat, conjugate(from.slice(3, 7) as Quat));
  return joints.map((j) => {
    const p = rotate(turn, [j[0] - from[0], j[1] - from[1], j[2] - from[2]]);
    return [to[0] + p[0], to[1] + p[1], to[2] + p[2], ...multiply(turn, j.slice(3, 7) as Quat)];
  });
}
