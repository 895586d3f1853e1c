"""Grid worlds of the paper: the 8x5 cliff world and the dog study's 6x3 grid, one code.

A `GridLayout` is the geometry as data (size, start, goal, cells to avoid) plus the
few questions the studies ask of it (where does a move lead, how far is the goal
without crossing an avoidance cell). `GridWorldEnv` wraps a layout as a Gymnasium
environment; the time limit (1000 steps) comes from the registration in
`study/envs/__init__.py`.

Coordinates are (x, y) with x to the right and y up, as in the paper ("starts in 0,0
and must get to 7,0"). A state index is y * width + x. Rewards are the paper's task
rewards: +5 for entering the goal (which ends the episode), -1 for entering an
avoidance cell, 0 otherwise; moving into a wall leaves the agent in place.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from functools import cached_property

import gymnasium as gym
import numpy as np
from gymnasium import spaces

Cell = tuple[int, int]

ACTIONS: tuple[str, ...] = ("up", "down", "left", "right")
MOVES: dict[str, Cell] = {"up": (0, 1), "down": (0, -1), "left": (-1, 0), "right": (1, 0)}
GOAL_REWARD = 5.0
AVOID_REWARD = -1.0


@dataclass(frozen=True)
class GridLayout:
    """A rectangular grid with a start, a terminal goal and cells to avoid."""

    name: str
    width: int
    height: int
    start: Cell
    goal: Cell
    avoid: tuple[Cell, ...]

    def __post_init__(self):
        # cells may arrive as lists (from JSON): store them as hashable (x, y) int tuples
        for name in ("start", "goal"):
            object.__setattr__(self, name, tuple(int(v) for v in getattr(self, name)))
        object.__setattr__(self, "avoid", tuple(tuple(int(v) for v in c) for c in self.avoid))
        for cell in (self.start, self.goal, *self.avoid):
            if not self.in_bounds(cell):
                raise ValueError(f"cell {cell} lies outside the {self.width}x{self.height} grid")

    # -- geometry -------------------------------------------------------------
    def in_bounds(self, cell: Cell) -> bool:
        x, y = cell
        return 0 <= x < self.width and 0 <= y < self.height

    def step(self, cell: Cell, action: str | int) -> Cell:
        """The cell reached by `action` from `cell`; a wall keeps the agent in place."""
        name = ACTIONS[action] if isinstance(action, (int, np.integer)) else action
        dx, dy = MOVES[name]
        nxt = (cell[0] + dx, cell[1] + dy)
        return nxt if self.in_bounds(nxt) else cell

    def cells(self) -> list[Cell]:
        """All cells in state-index order."""
        return [(x, y) for y in range(self.height) for x in range(self.width)]

    def safe_distances(self) -> dict[Cell, int]:
        """Steps from each avoidance-free cell to the goal without entering an avoidance cell (BFS).

        Cells that cannot reach the goal safely are left out, and so are the avoidance
        cells themselves.
        """
        avoid = set(self.avoid)
        dist = {self.goal: 0}
        queue = deque([self.goal])
        while queue:
            cell = queue.popleft()
            for dx, dy in MOVES.values():
                prev = (cell[0] + dx, cell[1] + dy)  # moves are symmetric
                if self.in_bounds(prev) and prev not in avoid and prev not in dist:
                    dist[prev] = dist[cell] + 1
                    queue.append(prev)
        return dist

    def is_shortest_safe_path(self, cells) -> bool:
        """True when `cells` walks, one legal move at a time, from its first cell to the goal
        without entering an avoidance cell, in exactly the BFS-shortest number of moves."""
        path = [tuple(c) for c in cells]
        dist = self.safe_distances()
        if not path or path[0] not in dist or path[-1] != self.goal:
            return False
        for here, there in zip(path, path[1:]):
            if there not in dist or there not in {self.step(here, a) for a in ACTIONS} or there == here:
                return False
        return len(path) - 1 == dist[path[0]]

    # -- tables for the batched learners (read-only numpy arrays) --------------
    @property
    def n_states(self) -> int:
        return self.width * self.height

    def index(self, cell: Cell) -> int:
        return cell[1] * self.width + cell[0]

    def cell_at(self, index: int) -> Cell:
        return (int(index) % self.width, int(index) // self.width)

    @cached_property
    def next_state(self) -> np.ndarray:
        """(states, actions) index of the state each move leads to."""
        table = np.array([[self.index(self.step(c, a)) for a in ACTIONS] for c in self.cells()])
        table.flags.writeable = False
        return table

    @cached_property
    def state_reward(self) -> np.ndarray:
        """(states,) task reward for entering each state."""
        r = np.zeros(self.n_states)
        for cell in self.avoid:
            r[self.index(cell)] = AVOID_REWARD
        r[self.index(self.goal)] = GOAL_REWARD
        r.flags.writeable = False
        return r

    @cached_property
    def terminal(self) -> np.ndarray:
        """(states,) True for the goal, which ends the episode."""
        t = np.zeros(self.n_states, dtype=bool)
        t[self.index(self.goal)] = True
        t.flags.writeable = False
        return t


LAYOUTS: dict[str, GridLayout] = {
    "cliff": GridLayout("cliff", 8, 5, start=(0, 0), goal=(7, 0), avoid=tuple((x, 0) for x in range(1, 7))),
    "dog": GridLayout("dog", 6, 3, start=(1, 0), goal=(5, 0), avoid=((2, 0), (3, 0), (4, 0))),
}


def get_layout(layout: str | GridLayout) -> GridLayout:
    if isinstance(layout, GridLayout):
        return layout
    try:
        return LAYOUTS[layout]
    except KeyError:
        raise ValueError(f"unknown grid layout {layout!r}; known: {', '.join(LAYOUTS)}") from None


class GridWorldEnv(gym.Env):
    """A grid world as a Gymnasium environment: Discrete states (y * width + x), four moves.

    `info["cell"]` gives the (x, y) cell. The goal terminates; avoidance cells only
    cost -1. Registered as coachlab/CliffWorld-v0 and coachlab/DogWorld-v0.
    """

    metadata = {"render_modes": ["ansi"], "render_fps": 4}

    def __init__(self, layout: str | GridLayout = "cliff", render_mode: str | None = None):
        self.layout = get_layout(layout)
        self.observation_space = spaces.Discrete(self.layout.n_states)
        self.action_space = spaces.Discrete(len(ACTIONS))
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"unsupported render_mode {render_mode!r}")
        self.render_mode = render_mode
        self._cell = self.layout.start

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._cell = self.layout.start
        return self.layout.index(self._cell), {"cell": self._cell}

    def step(self, action):
        if not self.action_space.contains(action):
            raise ValueError(f"invalid action {action!r}")
        self._cell = self.layout.step(self._cell, int(action))
        state = self.layout.index(self._cell)
        reward = float(self.layout.state_reward[state])
        terminated = bool(self.layout.terminal[state])
        return state, reward, terminated, False, {"cell": self._cell}

    def render(self):
        if self.render_mode != "ansi":
            return None
        lay, rows = self.layout, []
        for y in reversed(range(lay.height)):
            row = ""
            for x in range(lay.width):
                c = (x, y)
                row += "A" if c == self._cell else "G" if c == lay.goal else "x" if c in lay.avoid else "S" if c == lay.start else "."
            rows.append(row)
        return "\n".join(rows) + "\n"
