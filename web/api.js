// The JSON API of caslayout serve (docs/serve.md). Every call resolves to the parsed
// JSON, or throws an Error whose message is the server's (a 400 carries the CLI's).
export class ApiError extends Error {
  constructor(status, message, busy) {
    super(message);
    this.status = status;
    this.busy = !!busy;
  }
}

async function reply(r) {
  const text = await r.text();
  let j;
  try { j = JSON.parse(text); } catch { throw new ApiError(r.status, `HTTP ${r.status}: ${text.slice(0, 200)}`); }
  if (!r.ok) throw new ApiError(r.status, j.error || `HTTP ${r.status}`, j.busy);
  return j;
}

export const getJson = (path) => fetch(path).then(reply);
export const postJson = (path, body) =>
  fetch(path, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body) }).then(reply);

export async function upload(file, models) {
  const q = new URLSearchParams({ name: file.name, models });
  const r = await fetch(`/api/upload?${q}`, { method: 'POST', body: file });
  return reply(r);
}

// A download: the body of /api/export as a file.
export async function download(body) {
  const r = await fetch('/api/export', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body) });
  if (!r.ok) await reply(r);
  const blob = await r.blob();
  const cd = r.headers.get('Content-Disposition') || '';
  const m = /filename="([^"]+)"/.exec(cd);
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = m ? m[1] : `room.${body.format}`;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
  return a.download;
}
