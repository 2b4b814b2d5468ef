// Opens a page written by `texsal view` in headless Debian chromium `runs` times (a new tab each)
// and prints the time from navigation to the page's ready flag (decoded, uploaded, first frame
// drawn), median and range, and the browser's start-up time. Used by bench/viewer_bench.
//   node web/bench/open.mjs PAGE.html [runs=5]
import { pathToFileURL } from 'node:url';
import { launch, openPage } from '../test/browser.mjs';

const [page, runsArg] = process.argv.slice(2);
const runs = Number(runsArg ?? 5);
const t0 = performance.now();
const browser = await launch();
const startup = (performance.now() - t0) / 1000;
const times = [];
const errors = [];
for (let i = 0; i < runs; i += 1) {
  const a = performance.now();
  const p = await openPage(browser.context, pathToFileURL(page).href, errors);
  times.push((performance.now() - a) / 1000);
  await p.close();
}
await browser.close();
times.sort((x, y) => x - y);
const median = times[Math.floor(times.length / 2)];
console.log(`open to ready: median ${median.toFixed(2)} s (${times[0].toFixed(2)}-${times[times.length - 1].toFixed(2)} s over ${runs}), browser start ${startup.toFixed(2)} s`);
if (errors.length) {
  console.log(`page errors: ${errors.join('; ')}`);
  process.exit(1);
}
