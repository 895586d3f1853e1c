"""The robot study for a crowd: its protocol and texts, scoring a participant's robot, and what their presses say."""
