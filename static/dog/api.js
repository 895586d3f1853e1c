// The study API, with retries: an answer is never lost to a flaky network or a busy server.
// Retrying a POST is safe: the server stores one answer per trial and says 200 to a repeat.
// A busy server answers 503 with Retry-After: wait at least that long, plus a random
// share, so a crowd that was turned away does not come back all at the same moment.

export class ApiError extends Error {
  constructor(status, detail) {
    super(typeof detail === "string" ? detail : JSON.stringify(detail));
    this.status = status;
    this.detail = detail;
  }
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

export function retryDelay(attempt, response) {
  const asked = Number(response?.headers.get("Retry-After")) * 1000 || 0;
  const backoff = Math.min(500 * 2 ** attempt, 5000);
  return Math.max(asked, backoff) * (1 + Math.random() / 2);
}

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
    await sleep(retryDelay(attempt, response));
  }
}
