import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import type { Page } from '@playwright/test';

const ROOT = join(dirname(fileURLToPath(import.meta.url)), '..', '..');
const iwer = readFileSync(createRequire(import.meta.url).resolve('iwer/build/iwer.min.js'), 'utf8');

export interface ExpertStream {
  task: string;
  seed: number;
  steps: number;
  /** frames x 25 x 7, MuJoCo world, WebXR joint order. */
  joints: number[][][];
}

/** The real scripted expert's human hand stream (Python, closed loop in its own simulation of the task). */
export function expertStream(seed: number, task = 'valve'): ExpertStream {
  const out = join(mkdtempSync(join(tmpdir(), 'vrdagger-stream-')), `${task}-${seed}.json`);
  execFileSync(join(ROOT, '.venv', 'bin', 'python'), [join(ROOT, 'e2e', 'tools', 'expert_stream.py'), out, '--task', task, '--seed', String(seed)], {
    stdio: 'pipe',
  });
  return JSON.parse(readFileSync(out, 'utf8')) as ExpertStream;
}

/**
 * IWER (pinned 2.5.0) as a Quest 3 (or another of its headset profiles) with tracked hands, and a per-joint
 * driver for the right hand: IWER has no public per-joint API, so its per-frame hook `updateHandPose` is replaced on the right hand input to write
 * every joint space's offset matrix (IWER.P_SPACE, a private symbol) from `window.__handDrive`:
 * one sample of a MuJoCo-frame stream per XR frame (at most one per `minIntervalMs`, and only while the page
 * is connected, like an operator who waits for the link), plus an `offset` in metres.
 */
const DRIVER = `
;(() => {
  const JOINTS = ${JSON.stringify([
    'wrist', 'thumb-metacarpal', 'thumb-phalanx-proximal', 'thumb-phalanx-distal', 'thumb-tip',
    'index-finger-metacarpal', 'index-finger-phalanx-proximal', 'index-finger-phalanx-intermediate', 'index-finger-phalanx-distal', 'index-finger-tip',
    'middle-finger-metacarpal', 'middle-finger-phalanx-proximal', 'middle-finger-phalanx-intermediate', 'middle-finger-phalanx-distal', 'middle-finger-tip',
    'ring-finger-metacarpal', 'ring-finger-phalanx-proximal', 'ring-finger-phalanx-intermediate', 'ring-finger-phalanx-distal', 'ring-finger-tip',
    'pinky-finger-metacarpal', 'pinky-finger-phalanx-proximal', 'pinky-finger-phalanx-intermediate', 'pinky-finger-phalanx-distal', 'pinky-finger-tip',
  ])};
  const device = new IWER.XRDevice(IWER[window.__iwerProfile || 'metaQuest3']);
  device.primaryInputMode = 'hand';
  device.installRuntime({ forceInstall: true });
  window.__iwerDevice = device;
  const drive = window.__handDrive = { frames: null, index: 0, playing: false, offset: [0, 0, 0], minIntervalMs: 20, last: 0, applied: 0 };
  const P_SPACE = IWER.P_SPACE;
  const hand = device.hands.right;
  const original = hand.updateHandPose.bind(hand);
  const setMatrix = (m, p, q) => {
    const [x, y, z, w] = q, x2 = x + x, y2 = y + y, z2 = z + z;
    const xx = x * x2, xy = x * y2, xz = x * z2, yy = y * y2, yz = y * z2, zz = z * z2, wx = w * x2, wy = w * y2, wz = w * z2;
    m[0] = 1 - (yy + zz); m[1] = xy + wz; m[2] = xz - wy; m[3] = 0;
    m[4] = xy - wz; m[5] = 1 - (xx + zz); m[6] = yz + wx; m[7] = 0;
    m[8] = xz + wy; m[9] = yz - wx; m[10] = 1 - (xx + yy); m[11] = 0;
    m[12] = p[0]; m[13] = p[1]; m[14] = p[2]; m[15] = 1;
  };
  hand.updateHandPose = function () {
    const d = window.__handDrive;
    const h = window.__vrdagger;
    if (!d.frames || !h) return original();
    const now = performance.now();
    if (d.playing && h.status() === 'connected' && now - d.last >= d.minIntervalMs && d.index < d.frames.length - 1) {
      d.index++;
      d.last = now;
    }
    const sample = d.frames[d.index];
    const source = hand.inputSource;
    setMatrix(source.targetRaySpace[P_SPACE].offsetMatrix, [0, 0, 0], [0, 0, 0, 1]);
    for (let i = 0; i < JOINTS.length; i++) {
      const j = sample[i];
      const xr = h.xrFromMujoco([j[0] + d.offset[0], j[1] + d.offset[1], j[2] + d.offset[2], j[3], j[4], j[5], j[6]]);
      setMatrix(source.hand.get(JOINTS[i])[P_SPACE].offsetMatrix, xr.slice(0, 3), xr.slice(3));
    }
    d.applied++;
  };
})();`;

/** `profile`: one of IWER's headset configs (IWER.metaQuest3, IWER.metaQuestPro, ...). */
export async function installEmulatedHeadset(page: Page, profile = 'metaQuest3'): Promise<void> {
  await page.addInitScript({ content: `${iwer}\nwindow.__iwerProfile = ${JSON.stringify(profile)};\n${DRIVER}` });
}

export async function setDrive(page: Page, values: { frames?: number[][][]; index?: number; playing?: boolean; offset?: number[] }): Promise<void> {
  await page.evaluate((v) => Object.assign((window as unknown as { __handDrive: object }).__handDrive, v), values);
}

export async function driveIndex(page: Page): Promise<number> {
  return page.evaluate(() => (window as unknown as { __handDrive: { index: number } }).__handDrive.index);
}
