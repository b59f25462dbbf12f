import { PNG } from 'pngjs';

export interface PixelStats {
  width: number;
  height: number;
  /** Distinct colours after quantising each channel to 5 bits. */
  distinctColours: number;
  /** Standard deviation of luma (0..255). */
  lumaStdDev: number;
}

/** Decode a PNG and measure how much is drawn in it: a blank canvas has one colour and no variance. */
export function pixelStats(png: Buffer): PixelStats {
  const image = PNG.sync.read(png);
  const { width, height, data } = image;
  const colours = new Set<number>();
  let sum = 0;
  let sumSq = 0;
  const n = width * height;
  for (let i = 0; i < data.length; i += 4) {
    const r = data[i];
    const g = data[i + 1];
    const b = data[i + 2];
    colours.add(((r >> 3) << 10) | ((g >> 3) << 5) | (b >> 3));
    const luma = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    sum += luma;
    sumSq += luma * luma;
  }
  const mean = sum / n;
  return { width, height, distinctColours: colours.size, lumaStdDev: Math.sqrt(Math.max(0, sumSq / n - mean * mean)) };
}
