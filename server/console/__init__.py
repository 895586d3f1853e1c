"""The researcher console's server side: collaborator tokens, the audit log, the monitor and its stream,
a study's ZIP, a live session's timeline and watching one (docs/console.md)."""
