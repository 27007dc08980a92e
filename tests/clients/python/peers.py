"""Where the tests find Gymnasium: installed, else the peers' unchanged copy
(<root>/shared/peers/gymnasium-1.4.0 beside the checkout or a worktree of it),
which only tests' subprocesses put on PYTHONPATH."""
import importlib.util
import pathlib
from typing import Optional

REPO = pathlib.Path(__file__).resolve().parents[3]
_NAME = pathlib.Path("shared") / "peers" / "gymnasium-1.4.0"
PEERS = next((d / _NAME for d in REPO.parents if (d / _NAME / "gymnasium").is_dir()),
             REPO.parent / _NAME)


def gymnasium_path() -> Optional[str]:
    """'' when gymnasium is importable, the peers' copy if there, else None."""
    if importlib.util.find_spec("gymnasium") is not None:
        return ""
    return str(PEERS) if (PEERS / "gymnasium").is_dir() else None
