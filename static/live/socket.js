// The live session's WebSocket, kept open: after a network blip or a restarted server it
// reconnects by itself (backing off), and says what it is doing through onStatus.
// Close codes from the server: 4401 wrong token (give up), 4409 another connection drives
// the session (keep trying slowly: after a reload the old connection may linger a moment),
// 4503 too many live sessions on this server (keep trying slowly).

const STALL_MS = 5000;  // no message for this long: the connection is dead even if no close came
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

export class LiveSocket {
  constructor(url, { onMessage, onBinary, onStatus }) {
    this.url = url;
    this.onMessage = onMessage;
    this.onBinary = onBinary;
    this.onStatus = onStatus;
    this.ws = null;
    this.stopped = false;
    this.attempt = 0;
    this.connections = 0;
    this.lastMessage = 0;
    this.watchdog = setInterval(() => this.checkStall(), 1000);
  }

  get connected() {
    return this.ws?.readyState === WebSocket.OPEN;
  }

  /** Send a message now; false (nothing sent) while disconnected. */
  send(message) {
    if (!this.connected) return false;
    this.ws.send(JSON.stringify(message));
    return true;
  }

  stop() {
    this.stopped = true;
    clearInterval(this.watchdog);
    this.ws?.close(1000);
  }

  open() {
    if (this.stopped) return;
    this.onStatus({ state: this.connections ? "reconnecting" : "connecting", attempt: this.attempt });
    const ws = new WebSocket(this.url);
    ws.binaryType = "arraybuffer";
    this.ws = ws;
    ws.onopen = () => {
      this.lastMessage = performance.now();
      this.connections += 1;
      this.attempt = 0;
      this.onStatus({ state: "connected", reconnected: this.connections > 1 });
    };
    ws.onmessage = (e) => {
      this.lastMessage = performance.now();
      if (typeof e.data !== "string") return this.onBinary(e.data);
      let message;
      try {
        message = JSON.parse(e.data);
      } catch {
        return;
      }
      this.onMessage(message);
    };
    ws.onclose = (e) => {
      if (this.ws !== ws) return;
      this.ws = null;
      this.closed(e.code, e.reason);
    };
  }

  async closed(code, reason) {
    if (this.stopped) return;
    if (code === 4401) {
      this.stopped = true;
      this.onStatus({ state: "refused", code, reason });
      return;
    }
    this.attempt += 1;
    let wait = Math.min(250 * 2 ** this.attempt, 5000);
    if (code === 4409) wait = 2000;
    if (code === 4503) wait = 5000;
    this.onStatus({ state: code === 4409 ? "elsewhere" : code === 4503 ? "full" : "reconnecting",
                    attempt: this.attempt, code });
    await sleep(wait);
    this.open();
  }

  checkStall() {
    if (this.connected && performance.now() - this.lastMessage > STALL_MS) {
      const ws = this.ws;
      this.ws = null;
      ws.onclose = null;
      ws.close();
      this.closed(1006, "no messages");
    }
  }
}
