// The arena as the page sees it: sizes, the action order, and metres <-> canvas pixels.
// The numbers mirror study/robot/turtlebot.py (TurtleBotEnv); tests/static/test_live_page.py
// checks that they still do. The server may report the arena's side; ARENA is the fallback.

export const ARENA = 4.0;          // side of the square arena, m; (0, 0) is its centre, +y is up
export const DT = 0.033;           // simulated seconds per decision (study.robot.turtlebot.DT)
export const RADIUS = { robot: 0.175, ball: 0.10, cylinder: 0.12 };
// TurtleBotEnv.ACTIONS, in the environment's order (the order of a frame's "probs")
export const ACTIONS = ["forward", "backward", "rotate_cw", "rotate_ccw", "nothing"];
export const ACTION_LABELS = ["Forward", "Backward", "Turn right", "Turn left", "Nothing"];
export const COLOURS = { floor: "#e1e1dc", wall: "#5a5a5a", robot: "#1e3ca0", heading: "#ffffff",
                         ball: "#ff3caa", cylinder: "#ff8200", view: "rgba(120, 135, 190, 0.16)" };
export const HFOV = (57 * Math.PI) / 180; // the camera's horizontal field of view (CameraSpec.hfov_deg)

/** Metres <-> pixels for a square canvas `size` CSS pixels wide showing an arena `side` metres wide. */
export function geometry(size, side = ARENA) {
  const scale = size / side;
  const half = side / 2;
  return {
    scale, half, side,
    toPx: (x, y) => [(x + half) * scale, (half - y) * scale],
    toMetres: (px, py) => [px / scale - half, half - py / scale],
    inside: (x, y, r) => Math.abs(x) <= half - r && Math.abs(y) <= half - r,
  };
}

/** Somewhere to add an object: a metre ahead of the robot if that is free, else the first free spot. */
export function freeSpot(frame, what, side = ARENA) {
  const { inside } = geometry(1, side);
  const r = RADIUS[what];
  const others = [["robot", frame.robot], ["ball", frame.ball], ["cylinder", frame.cylinder]]
    .filter(([name, pose]) => name !== what && pose);
  const clear = ([x, y]) => inside(x, y, r + 0.05)
    && others.every(([name, p]) => Math.hypot(p.x - x, p.y - y) > RADIUS[name] + r + 0.15);
  const { x, y, heading } = frame.robot;
  const q = side / 4;
  const candidates = [[x + Math.cos(heading), y + Math.sin(heading)], [0, 0], [q, q], [-q, q], [-q, -q], [q, -q]];
  return candidates.find(clear) ?? null;
}
