import { createElement } from 'react';
import { renderToStaticMarkup } from 'react-dom/server';
import { describe, expect, it } from 'vitest';
import { SnippetCard } from './SnippetCard';

const snippet = { id: 'a'.repeat(32), rank: 2, centre_step: 50, window_steps: 40, start_step: 30, stop_step: 70, uncertainty_peak: 0.08, video_url: null, poses_url: null };
const card = (video_url: string | null) =>
  renderToStaticMarkup(createElement(SnippetCard, { snippet: { ...snippet, video_url }, watching: false, disabled: false, onWatch: () => {}, onPick: () => {} }));

describe('SnippetCard', () => {
  it('says the media is not ready yet instead of an empty video', () => {
    const html = card(null);
    expect(html).toContain('data-testid="media-pending-2"');
    expect(html).toContain('not ready yet');
    expect(html).not.toContain('<video');
  });

  it('plays the video once the worker wrote it', () => {
    const html = card('/api/snippets/x/video.mp4');
    expect(html).toContain('<video');
    expect(html).toContain('src="/api/snippets/x/video.mp4"');
    expect(html).not.toContain('media-pending');
  });
});
