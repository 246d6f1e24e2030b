#!/usr/bin/env node
// Dependency-free static file server for the meshmatch web page (dist/ by default).
//
//   node scripts/serve.mjs [PORT] [--port PORT] [--root DIR]
//   PORT may also come from $MESHMATCH_PORT or $PORT; default 8080; 0 picks a free port.
//
// Binds 127.0.0.1 only. Every response carries COOP/COEP/CORP headers so the page is
// cross-origin isolated (SharedArrayBuffer, hence the threaded WebAssembly build, is available).
// Prints "meshmatch: serving http://127.0.0.1:PORT/" on stdout once listening.

import { createServer } from 'node:http';
import { createReadStream, promises as fsp } from 'node:fs';
import { dirname, extname, join, resolve, sep } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));

function parseArgs(argv) {
  let port = process.env.MESHMATCH_PORT ?? process.env.PORT ?? '8080';
  let root = join(here, '..', 'dist');
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === '--port' || a === '-p') port = argv[++i];
    else if (a.startsWith('--port=')) port = a.slice(7);
    else if (a === '--root') root = argv[++i];
    else if (a.startsWith('--root=')) root = a.slice(7);
    else if (a === '--help' || a === '-h') {
      process.stdout.write('usage: node scripts/serve.mjs [PORT] [--port PORT] [--root DIR]\n');
      process.exit(0);
    } else if (/^\d+$/.test(a)) port = a;
    else {
      process.stderr.write(`meshmatch serve: unknown argument ${JSON.stringify(a)}\n`);
      process.exit(2);
    }
  }
  if (root === undefined || port === undefined || !/^\d+$/.test(String(port)) || Number(port) > 65535) {
    process.stderr.write(`meshmatch serve: bad port or root\n`);
    process.exit(2);
  }
  return { port: Number(port), root: resolve(root) };
}

const MIME = {
  '.html': 'text/html; charset=utf-8',
  '.htm': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.mjs': 'text/javascript; charset=utf-8',
  '.cjs': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8',
  '.json': 'application/json; charset=utf-8',
  '.map': 'application/json; charset=utf-8',
  '.wasm': 'application/wasm',
  '.glb': 'model/gltf-binary',
  '.gltf': 'model/gltf+json',
  '.bin': 'application/octet-stream',
  '.off': 'application/octet-stream',
  '.ply': 'application/octet-stream',
  '.obj': 'model/obj',
  '.png': 'image/png',
  '.jpg': 'image/jpeg',
  '.jpeg': 'image/jpeg',
  '.gif': 'image/gif',
  '.webp': 'image/webp',
  '.svg': 'image/svg+xml',
  '.ico': 'image/x-icon',
  '.txt': 'text/plain; charset=utf-8',
  '.md': 'text/markdown; charset=utf-8',
  '.tsv': 'text/tab-separated-values; charset=utf-8',
  '.csv': 'text/csv; charset=utf-8',
};

const SECURITY_HEADERS = {
  'Cross-Origin-Opener-Policy': 'same-origin',
  'Cross-Origin-Embedder-Policy': 'require-corp',
  'Cross-Origin-Resource-Policy': 'same-origin',
  'X-Content-Type-Options': 'nosniff',
  'Cache-Control': 'no-cache',
};

function sendText(req, res, status, text, extra = {}) {
  const body = Buffer.from(text + '\n', 'utf8');
  res.writeHead(status, { ...SECURITY_HEADERS, 'Content-Type': 'text/plain; charset=utf-8',
    'Content-Length': body.length, ...extra });
  res.end(req.method === 'HEAD' ? undefined : body);
}

// Maps a request path to a file under root, or null when it is not allowed.
function resolvePath(root, rawUrl) {
  let pathname;
  try {
    pathname = new URL(rawUrl, 'http://127.0.0.1').pathname;
    pathname = decodeURIComponent(pathname);
  } catch {
    return null;
  }
  if (pathname.includes('\0') || pathname.includes('\\')) return null;
  const parts = pathname.split('/');
  // Refuse dot segments outright (URL parsing already collapses most ../); hide dot files.
  if (parts.some((p) => p === '..' || p === '.')) return null;
  const hidden = parts.some((p) => p.startsWith('.'));
  const full = resolve(root, '.' + pathname);
  if (full !== root && !full.startsWith(root + sep)) return null;
  return { full, hidden, trailingSlash: pathname.endsWith('/') };
}

async function handle(root, req, res) {
  if (req.method !== 'GET' && req.method !== 'HEAD') {
    return sendText(req, res, 405, 'method not allowed', { Allow: 'GET, HEAD' });
  }
  const r = resolvePath(root, req.url);
  if (!r) return sendText(req, res, 400, 'bad request');
  let file = r.full;
  let st;
  try {
    if (r.hidden) throw new Error('hidden');
    st = await fsp.stat(file);
    if (st.isDirectory()) {
      if (!r.trailingSlash) {
        const u = new URL(req.url, 'http://127.0.0.1');
        return sendText(req, res, 301, 'moved', { Location: u.pathname + '/' + u.search });
      }
      file = join(file, 'index.html');
      st = await fsp.stat(file);
    }
    if (!st.isFile()) throw new Error('not a file');
  } catch {
    return sendText(req, res, 404, 'not found');
  }
  const type = MIME[extname(file).toLowerCase()] ?? 'application/octet-stream';
  res.writeHead(200, { ...SECURITY_HEADERS, 'Content-Type': type, 'Content-Length': st.size,
    'Last-Modified': st.mtime.toUTCString() });
  if (req.method === 'HEAD') return res.end();
  const stream = createReadStream(file);
  stream.on('error', () => res.destroy());
  stream.pipe(res);
}

const { port, root } = parseArgs(process.argv.slice(2));
const server = createServer((req, res) => {
  handle(root, req, res).catch(() => {
    if (!res.headersSent) sendText(req, res, 500, 'internal error');
    else res.destroy();
  });
});
server.on('error', (e) => {
  process.stderr.write(`meshmatch serve: ${e.message}\n`);
  process.exit(1);
});
server.listen(port, '127.0.0.1', () => {
  const addr = server.address();
  process.stdout.write(`meshmatch: serving http://127.0.0.1:${addr.port}/\n`);
});
const stop = () => {
  server.close(() => process.exit(0));
  server.closeAllConnections();
};
process.on('SIGINT', stop);
process.on('SIGTERM', stop);
