import { describe, expect, it } from 'vitest';
import { mujocoFromXr, xrFromMujoco } from './xrFrame';

describe('XR <-> MuJoCo frames', () => {
  it('puts the XR origin at the operator station, facing +x, with y up -> z up', () => {
    const out = new Array<number>(7);
    // 1.5 m up and 0.5 m forward (-z in WebXR) from the origin
    mujocoFromXr({ x: 0, y: 1.5, z: -0.5 }, { x: 0, y: 0, z: 0, w: 1 }, out);
    expect(out[0]).toBeCloseTo(-0.65 + 0.5);
    expect(out[1]).toBeCloseTo(0);
    expect(out[2]).toBeCloseTo(1.5);
    // a WebXR right (+x) is MuJoCo -y (y is left)
    mujocoFromXr({ x: 1, y: 0, z: 0 }, { x: 0, y: 0, z: 0, w: 1 }, out);
    expect(out[1]).toBeCloseTo(-1);
  });

  it('round-trips poses', () => {
    const pose = [0.23, 0.016, 1.004, 0.999, 0.022, -0.0166, -0.0298];
    const n = Math.hypot(...pose.slice(3));
    const unit = [...pose.slice(0, 3), ...pose.slice(3).map((x) => x / n)];
    const [px, py, pz, qx, qy, qz, qw] = xrFromMujoco(unit);
    const back = new Array<number>(7);
    mujocoFromXr({ x: px, y: py, z: pz }, { x: qx, y: qy, z: qz, w: qw }, back);
    back.forEach((value, i) => expect(value).toBeCloseTo(unit[i], 5));
  });
});
