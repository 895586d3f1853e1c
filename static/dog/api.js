// The study API, with retries: an answer is never lost to a flaky network.
// Retrying a POST is safe: the server stores one answer per trial and says 200 to a repeat.
// A 503 (server busy) is waited out for its Retry-After, with jitter.

export class ApiError extends Error {
  constructor(status, detail) {
    super(typeof detail === "string" ? detail : JSON.stringify(detail));
    this.status = status;
    this.detail = detail;
  }
}

/** The study this page serves: /s/{slug}/ names it; null on /study/ and /robot-study/ (the default studies,
 *  whose APIs keep their old URLs). */
export const studySlug = location.pathname.match(/^\/s\/([a-z0-9][a-z0-9-]*)\//)?.[1] ?? null;

/** Why a 409 refused a registration: the worker took part already, or the study is not taking anyone now. */
export const TOOK_PART = "already participated";

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

export async function call(method, path, { body, token, onRetry } = {}) {
  const headers = { Accept: "application/json" };
  if (body !== undefined) headers["Content-Type"] = "application/json";
  if (token) headers.Authorization = `Bearer ${token}`;
  for (let attempt = 0; ; attempt++) {
    let response;
    try {
      response = await fetch(path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
    } catch (err) {
      response = null; // offline or server restarting: try again
    }
    if (response && response.status < 500) {
      const data = await response.json().catch(() => ({}));
      if (!response.ok) throw new ApiError(response.status, data.detail ?? response.statusText);
      return { status: response.status, data };
    }
    onRetry?.(attempt);
    // a busy server (503) says how long to wait; jitter spreads a crowd's retries apart
    const after = Number(response?.status === 503 && response.headers.get("Retry-After"));
    await sleep(after > 0 ? after * 1000 * (0.5 + Math.random()) : Math.min(500 * 2 ** attempt, 5000));
  }
}

/** A participant's token, made by the page and saved before the first request, so that a lost answer to it can be retried. */
export function newToken() {
  const bytes = crypto.getRandomValues(new Uint8Array(32));
  return btoa(String.fromCharCode(...bytes)).replace(/\+/g, "-").replace(/\//g, "_").replace(/=+$/, "");
}
