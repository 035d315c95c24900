// Shared by the browser tests: Debian's Chromium driven by playwright-core (which downloads
// no browser), a fresh profile per launch, the package packed and unpacked like npm would.

import { chromium } from 'playwright-core';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';

export const ROOT = fileURLToPath(new URL('../../', import.meta.url));
export const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';

const ARGS = [
  '--headless',
  '--no-sandbox',
  '--disable-gpu',
  '--disable-quic',
  '--no-first-run',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
  '--use-angle=swiftshader',
  '--enable-unsafe-swiftshader',
];

/** A temporary directory, removed at process exit. */
export function tempDir(prefix) {
  const d = mkdtempSync(join(tmpdir(), prefix));
  process.on('exit', () => rmSync(d, { recursive: true, force: true }));
  return d;
}

/**
 * Launches Chromium with a fresh user data dir. The returned context's `logs` collects the
 * pages' console messages and errors (printed by the tests when they fail).
 */
export async function launch() {
  if (!existsSync(CHROMIUM)) throw new Error(`${CHROMIUM} not found: scripts/setup.sh installs Debian's chromium`);
  const profile = tempDir('delmesh-chromium-');
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    args: ARGS,
  });
  context.logs = [];
  context.on('page', (page) => watch(context, page));
  for (const p of context.pages()) watch(context, p);
  return context;
}

function watch(context, page) {
  page.on('console', (m) => context.logs.push(`console.${m.type()}: ${m.text()}`));
  page.on('pageerror', (e) => context.logs.push(`pageerror: ${e.message}`));
  page.on('requestfailed', (r) => context.logs.push(`requestfailed: ${r.url()} ${r.failure() && r.failure().errorText}`));
}

/** `npm pack` of the repository into `dir`; returns the tarball's path. */
export function pack(dir) {
  const out = execFileSync('npm', ['pack', '--silent', '--pack-destination', dir], { cwd: ROOT, encoding: 'utf8' });
  return join(dir, out.trim().split('\n').pop());
}

/** Unpacks a tarball to `dir/node_modules/delmesh`, as `npm install` would lay it out. */
export function unpack(tgz, dir) {
  const target = join(dir, 'node_modules', 'delmesh');
  mkdirSync(target, { recursive: true });
  execFileSync('tar', ['-xzf', tgz, '-C', target, '--strip-components=1']);
  return target;
}
