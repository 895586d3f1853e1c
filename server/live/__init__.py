"""Live sessions on the server: the runner, the socket's driver and protocol, storage and exports (docs/live.md)."""
