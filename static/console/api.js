// The console's side of the admin API: the token kept in this tab's sessionStorage and sent as
// a Bearer header (no cookie), JSON calls with the server's `detail` as the error, files, CSVs
// and the events stream, read with fetch so that it too carries the header (EventSource cannot).

const KEY = "coachlab:console:token";

export class ApiError extends Error {
  constructor(status, detail) {
    super(typeof detail === "string" ? detail : JSON.stringify(detail));
    this.status = status;
    this.detail = detail;
  }
}

export const token = {
  get: () => sessionStorage.getItem(KEY),
  set: (value) => sessionStorage.setItem(KEY, value),
  clear: () => sessionStorage.removeItem(KEY),
};

/** Called with the error when the server says the token is no good (401 or 403 on who we are). */
let onRefused = () => {};
export const whenRefused = (handler) => { onRefused = handler; };
/** The token was refused elsewhere than on a route (the event stream's `refused`, a socket's 4401). */
export const refused = (words) => onRefused(new ApiError(401, words));

function headers(extra = {}) {
  const h = { ...extra };
  const t = token.get();
  if (t) h.Authorization = `Bearer ${t}`;
  return h;
}

async function failed(response) {
  const data = await response.json().catch(() => ({}));
  const err = new ApiError(response.status, data.detail ?? response.statusText);
  if (response.status === 401) onRefused(err);
  return err;
}

/** A JSON call; resolves with the body, rejects with ApiError (status and detail). */
export async function call(method, path, body) {
  const response = await fetch(path, {
    method, headers: headers({ Accept: "application/json", ...(body === undefined ? {} : { "Content-Type": "application/json" }) }),
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  if (!response.ok) throw await failed(response);
  return response.status === 204 ? null : response.json();
}

/** A file's bytes as a Blob (the export ZIP). */
export async function blob(path) {
  const response = await fetch(path, { headers: headers() });
  if (!response.ok) throw await failed(response);
  return response.blob();
}

/** A text resource (a CSV, the report's HTML). */
export async function text(path) {
  const response = await fetch(path, { headers: headers() });
  if (!response.ok) throw await failed(response);
  return response.text();
}

/** RFC 4180 CSV -> rows as objects keyed by the header line. */
export function parseCsv(source) {
  const rows = [];
  let row = [], field = "", quoted = false;
  for (let i = 0; i < source.length; i++) {
    const c = source[i];
    if (quoted) {
      if (c === '"' && source[i + 1] === '"') { field += '"'; i++; }
      else if (c === '"') quoted = false;
      else field += c;
    } else if (c === '"') quoted = true;
    else if (c === ",") { row.push(field); field = ""; }
    else if (c === "\n" || c === "\r") {
      if (c === "\r" && source[i + 1] === "\n") i++;
      row.push(field); rows.push(row); row = []; field = "";
    } else field += c;
  }
  if (field || row.length) { row.push(field); rows.push(row); }
  const [head, ...body] = rows;
  return (body || []).filter((r) => r.length > 1 || r[0]).map((r) => Object.fromEntries(head.map((h, k) => [h, r[k] ?? ""])));
}

export const csv = async (path) => parseCsv(await text(path));

/** Server-sent events from `path`, each `data:` line parsed as JSON and handed to onEvent; onState hears
 *  "open", "retrying" and "closed". Reconnects by itself; returns a function that stops it. A `refused`
 *  event (the token was revoked meanwhile) ends it and signs out. */
export function events(path, { onEvent, onState }) {
  let stopped = false;
  let controller = null;
  (async () => {
    for (let attempt = 0; !stopped; attempt++) {
      controller = new AbortController();
      try {
        const response = await fetch(path, { headers: headers({ Accept: "text/event-stream" }), signal: controller.signal });
        if (!response.ok) {
          const err = await failed(response);
          onState("closed", err);
          if (response.status < 500) return;
        } else {
          attempt = 0;
          onState("open");
          const reader = response.body.pipeThrough(new TextDecoderStream()).getReader();
          let buffer = "";
          for (;;) {
            const { value, done } = await reader.read();
            if (done) break;
            buffer += value;
            let end;
            while ((end = buffer.search(/\r?\n\r?\n/)) >= 0) {
              const chunk = buffer.slice(0, end);
              buffer = buffer.slice(end).replace(/^\r?\n\r?\n/, "");
              const lines = chunk.split(/\r?\n/);
              const data = lines.filter((l) => l.startsWith("data:")).map((l) => l.slice(5).trimStart()).join("\n");
              if (lines.some((l) => /^event:\s*refused$/.test(l))) {
                stopped = true;
                onState("closed", new ApiError(401, "refused"));
                let words = "the token was refused";
                try { words = JSON.parse(data).detail ?? words; } catch { /* keep the words */ }
                refused(words);
                return;
              }
              if (data) {
                try { onEvent(JSON.parse(data)); } catch { /* a comment or keep-alive */ }
              }
            }
          }
        }
      } catch {
        if (stopped) return;
      }
      if (stopped) return;
      onState("retrying");
      await new Promise((r) => setTimeout(r, Math.min(500 * 2 ** attempt, 5000)));
    }
  })();
  return () => { stopped = true; controller?.abort(); };
}
