"""A study's ZIP (GET /api/admin/studies/{slug}/export.zip) holds what `coachlab export --study` writes, byte
for byte, plus study.json and audit.csv; on a real server (SQLite and PostgreSQL)."""

from __future__ import annotations

import csv
import io
import zipfile

from server.cli import main
from tests.factories import answer_all


def test_the_zip_holds_the_exports_files_byte_for_byte_and_the_audit_log(api, admin, live_server, tmp_path, capsys):
    assert api.post("/api/admin/studies", json={"slug": "pilot", "kind": "dog"}, headers=admin).status_code == 201
    assert api.patch("/api/admin/studies/pilot", json={"status": "open"}, headers=admin).status_code == 200
    for _ in range(2):
        answer_all(api, api.post("/api/studies/pilot/participants", json={"platform": "direct"}).json())
    answer_all(api, api.post("/api/participants", json={"platform": "direct"}).json())  # the dog study's
    r = api.get("/api/admin/studies/pilot/export.zip", headers=admin)
    assert r.status_code == 200 and r.headers["content-type"] == "application/zip"
    assert r.headers["content-disposition"] == 'attachment; filename="pilot-export.zip"'
    archive = zipfile.ZipFile(io.BytesIO(r.content))
    assert main(["export", "--study", "pilot", "--out", str(tmp_path), "--database-url",
                 live_server.settings.database_url]) == 0
    capsys.readouterr()
    written = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    assert "study.json" in written and "responses.csv" in written
    assert sorted(archive.namelist()) == sorted([*written, "audit.csv"])
    for name, body in written.items():
        assert (name, archive.read(name)) == (name, body)
    rows = list(csv.DictReader(io.StringIO(archive.read("audit.csv").decode())))
    assert [(r["actor"], r["action"]) for r in rows] == [("admin", "create"), ("admin", "open"), ("admin", "export")]
    assert '"zip": true' in rows[-1]["detail"]
    participants = list(csv.DictReader(io.StringIO(archive.read("participants.csv").decode())))
    assert len(participants) == 2 and {p["study"] for p in participants} == {"pilot"}


def test_a_zip_of_an_unknown_or_someone_elses_study_is_refused(api, admin):
    r = api.get("/api/admin/studies/nowhere/export.zip", headers=admin)
    assert (r.status_code, r.json()) == (404, {"detail": "no study has this slug"})
    assert api.get("/api/admin/studies/dog/export.zip").status_code == 401
