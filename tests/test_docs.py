"""The docs stay true to the code: env cards are generated from the task docstrings."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import coopskill_envs

ROOT = Path(__file__).resolve().parent.parent


def test_env_cards_are_current():
    result = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "build_env_cards.py"), "--check"],
        capture_output=True, text=True,
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_every_env_card_has_its_picture_and_the_required_sections():
    for path in sorted((ROOT / "docs" / "envs").glob("*.md")):
        text = path.read_text()
        for section in ("## Action space", "## Observation space", "## Rewards", "## Episode end",
                        "## Arguments", "## Version history"):
            assert section in text, f"{path.name} lacks {section}"
        for image in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text):
            assert (path.parent / image).resolve().exists(), f"{path.name}: missing {image}"


def test_readme_has_one_main_and_one_test_command():
    readme = (ROOT / "README.md").read_text()
    for marker in ("main-command", "test-command"):
        block = re.search(rf"<!-- {marker} -->\n```bash\n(.+?)\n```\n<!-- /{marker} -->", readme, re.S)
        assert block and "\n" not in block.group(1), f"README needs one line in its {marker} block"
    for name in coopskill_envs.list_envs():
        assert name in readme, f"README does not mention {name}"


#: A newcomer reads this far before the first command; no paragraph there runs past it.
MAX_WORDS_BEFORE_FIRST_COMMAND = 80


def test_readme_reaches_its_first_command_in_short_paragraphs():
    readme = (ROOT / "README.md").read_text()
    before = readme[:readme.index("```bash")]
    for paragraph in re.split(r"\n\s*\n", before):
        if paragraph.lstrip().startswith(("|", "#", "!", "<!--")):
            continue  # tables, headings, pictures, markers
        words = len(paragraph.split())
        assert words <= MAX_WORDS_BEFORE_FIRST_COMMAND, f"{words} words: {paragraph[:80]!r}..."


def test_readme_shows_a_results_row_for_every_current_task():
    readme = (ROOT / "README.md").read_text()
    results = readme[readme.index("## Results on the current task versions"):]
    results = results[:results.index("\n## ", 1)]
    rows = [line for line in results.splitlines() if line.startswith("| `")]
    for name in coopskill_envs.list_envs():
        assert any(row.startswith(f"| `{name}`") for row in rows), f"no results row for {name}"
