// Keys and gamepad buttons -> the page's commands: "+1", "+4", "-1", "pause" (pause or
// continue), "reset" (the robot) and "mode" (train or test). A held key or button counts once.
//
// The gamepad is read through the Gamepad API's standard mapping, laid out like the Wii
// remote the paper's trainer held (the paper does not say which button did what):
//   A / Cross (0), d-pad up (12)          +1   (the Wii remote's A, under the thumb)
//   Y / Triangle (3), right bumper (5)    +4   (the Wii remote's 2)
//   B / Circle (1), right trigger (7),    -1   (the Wii remote's B trigger)
//     d-pad down (13)
//   Start / + (9)                         pause / continue (the Wii remote's +)
//   Back / Select / - (8)                 train / test (the Wii remote's -)
//   X / Square (2)                        reset the robot (the Wii remote's 1)

const KEYS = { "1": "+1", ArrowUp: "+1", "4": "+4", "-": "-1", ArrowDown: "-1", " ": "pause",
               r: "reset", R: "reset", t: "mode", T: "mode" };
export const GAMEPAD = { 0: "+1", 12: "+1", 3: "+4", 5: "+4", 1: "-1", 7: "-1", 13: "-1",
                         9: "pause", 8: "mode", 2: "reset" };

/** Call `command(name, source)` for each key press; returns nothing. */
export function listenToKeys(command) {
  const ours = (e) => !e.ctrlKey && !e.metaKey && !e.altKey && KEYS[e.key];
  document.addEventListener("keydown", (e) => {
    const name = ours(e);
    if (!name) return;
    e.preventDefault(); // no scrolling, and space does not also press a focused button
    if (!e.repeat) command(name, "key");
  });
  document.addEventListener("keyup", (e) => {
    if (ours(e) === "pause") e.preventDefault(); // a focused button would fire on space's keyup
  });
}

/** Poll the gamepads (call once per animation frame); rising edges become commands. */
export function gamepadPoller(command) {
  const held = new Map(); // pad index -> Set of pressed button indices
  return function poll() {
    const pads = navigator.getGamepads ? navigator.getGamepads() : [];
    let connected = 0;
    for (const pad of pads) {
      if (!pad || !pad.connected) continue;
      connected += 1;
      const before = held.get(pad.index) ?? new Set();
      const now = new Set();
      pad.buttons.forEach((b, i) => {
        if (b.pressed) now.add(i);
        if (b.pressed && !before.has(i) && GAMEPAD[i]) command(GAMEPAD[i], "gamepad");
      });
      held.set(pad.index, now);
    }
    return connected;
  };
}
