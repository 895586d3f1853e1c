// This participant's saved state in localStorage, re-read on every access so two tabs
// never overwrite each other with stale copies. Where the browser refuses storage
// (a third-party iframe with storage blocked), it falls back to memory and says so.

export function storage(key) {
  let memory = {};
  let persistent = true;
  try {
    localStorage.setItem(`${key}:probe`, "1");
    localStorage.removeItem(`${key}:probe`);
  } catch {
    persistent = false;
  }
  const read = () => (persistent ? JSON.parse(localStorage.getItem(key) || "{}") : memory);
  return {
    persistent,
    get: read,
    save(patch) {
      const next = { ...read(), ...patch };
      if (persistent) localStorage.setItem(key, JSON.stringify(next));
      else memory = next;
    },
    clear() {
      if (persistent) localStorage.removeItem(key);
      memory = {};
    },
  };
}
