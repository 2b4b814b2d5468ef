// A PNG of a page that `texsal view` wrote, as headless Debian chromium shows it (the whole
// window: the view and the panel), after the page's ready flag; for documentation and scripts.
//   node web/tools/screenshot.mjs PAGE.html OUT.png ["?face=12&mode=blend"] [WIDTHxHEIGHT]
import { pathToFileURL } from 'node:url';
import { launch, openPage } from '../test/browser.mjs';

const [page, out, query = '', size = '1000x700'] = process.argv.slice(2);
if (!page || !out) {
  console.error('usage: node web/tools/screenshot.mjs PAGE.html OUT.png ["?query"] [WIDTHxHEIGHT]');
  process.exit(2);
}
const [width, height] = size.split('x').map(Number);
const browser = await launch();
const errors = [];
try {
  const p = await openPage(browser.context, pathToFileURL(page).href + query, errors);
  await p.setViewportSize({ width, height });
  await p.waitForTimeout(300); // a frame at the new size
  await p.screenshot({ path: out });
  console.log(`wrote ${out}: ${width}x${height}${errors.length ? `; page errors: ${errors.join('; ')}` : ''}`);
} finally {
  await browser.close();
}
process.exit(errors.length ? 1 : 0);
