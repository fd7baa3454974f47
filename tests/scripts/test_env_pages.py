"""The environment pages, stills and videos the README links: present and up to date."""

from __future__ import annotations

from pathlib import Path

import lfd_envs
from tests._scripts import run_script

ROOT = Path(__file__).resolve().parents[2]


def test_every_env_page_matches_the_code() -> None:
    # Fails, naming the pages, when a factory's docstring or a scene's views changed
    # without `python scripts/env_pages.py`.
    done = run_script("env_pages.py", "--check")
    assert f"{len(lfd_envs.registered_ids())} pages up to date" in done.stdout


def test_every_page_links_a_committed_still_and_a_small_video() -> None:
    for env_id in lfd_envs.registered_ids():
        name = env_id.removeprefix("lfd/")
        text = (ROOT / "docs" / "envs" / f"{name}.md").read_text()
        for media in (f"../media/{name}.png", f"../media/{name}.mp4"):
            assert media in text
            path = ROOT / "docs" / "envs" / media
            assert 1_000 < path.stat().st_size < 2_000_000, path  # present, and < 2 MB


def test_record_videos_quick_writes_a_playable_mp4(tmp_path: Path) -> None:
    run_script("record_videos.py", "--quick", "--out", str(tmp_path))
    video = tmp_path / "PandaThrowing-v1.mp4"
    assert video.read_bytes()[4:8] == b"ftyp"  # an MP4 container


def test_the_readme_shows_every_ids_still_and_links_its_video_and_page() -> None:
    text = (ROOT / "README.md").read_text()
    for env_id in lfd_envs.registered_ids():
        name = env_id.removeprefix("lfd/")
        for link in (f"docs/media/{name}.png", f"docs/media/{name}.mp4", f"docs/envs/{name}.md"):
            assert link in text, link
