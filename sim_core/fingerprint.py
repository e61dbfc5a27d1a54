"""The fingerprint of a timing policy's training: a hash of everything the learned weights depend on.

A policy learns the timing of one body, one set of controllers and one throw suite. When any of them
changes, the weights are stale: they still load and run, but they were learned against something else.
``fingerprint(root)`` hashes each input separately (``inputs``, {name: hex digest}) and all of them together
(``sha256``); ``train`` stores it in the policy file's meta, ``check`` compares it with the present one.

The inputs, each named by the file that holds it:

- ``rigs/catcher/catcher.xml``: the MJCF, canonicalised (comments and layout do not count);
- ``rigs/catcher/gains.toml``, ``rigs/catcher/joints.toml``: the parsed tables (comments do not count);
- ``sim_core/throws.py``: the throw suite, as the first ``SUITE_SAMPLES`` throws it draws and their
  episode seeds (a change to its sampler or its constants changes them);
- ``sim_core/policy.py``: the learning state, the feature layout, the deciding phases and the decision
  interval;
- ``sim_core/episode.py``: ``EPISODE_VERSION``, the version of the episode and controller code;
- ``sim_core/bodyspec.py``: the bodies the policy is meant for (``BODY_RANGE``) and the rule that scales
  the model, the gains (rigs/catcher/gains_units.toml) and the suite for them.

The files are read from ``root`` (a checkout, by default this one); the code inputs come from the
imported ``sim_core``.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

from . import bodyspec
from .episode import EPISODE_VERSION
from .policy import DECIDING, DECISION_INTERVAL, STATE, feature_layout
from .throws import TIERS, episode_seed, suite_throw

ROOT = Path(__file__).resolve().parent.parent
MJCF, GAINS, JOINTS = "rigs/catcher/catcher.xml", "rigs/catcher/gains.toml", "rigs/catcher/joints.toml"
SUITE, FEATURES, EPISODE = "sim_core/throws.py", "sim_core/policy.py", "sim_core/episode.py"
BODY = "sim_core/bodyspec.py"
BODY_RANGE = (1.55, 1.95)   # m, the body heights (mass by BMI 22 or a rig's) the bundled policy is meant for
SUITE_SAMPLES = 30        # throws of the suite that stand for its definition (10 per tier)
RETRAIN = "make policy"   # the command that retrains the bundled policy


def digest(data) -> str:
    """The first 16 hex digits of the SHA-256 of ``data`` (bytes, or a JSON-ready value)."""
    if not isinstance(data, bytes):
        data = json.dumps(data, sort_keys=True, allow_nan=False).encode()
    return hashlib.sha256(data).hexdigest()[:16]


def _read(root: Path, name: str) -> bytes:
    """The bytes of ``root/name``; ValueError naming the file if it cannot be read."""
    try:
        return (root / name).read_bytes()
    except OSError as e:
        raise ValueError(f"{root / name}: cannot be read for the policy fingerprint ({e.strerror or e})") from e


def _toml(root: Path, name: str) -> dict:
    """The parsed TOML file ``root/name``; ValueError naming it if it is not TOML."""
    try:
        return tomllib.loads(_read(root, name).decode())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ValueError(f"{root / name}: not a TOML file ({e})") from e


def _mjcf(root: Path, name: str) -> bytes:
    """The canonical XML (C14N 2.0, no comments, no whitespace-only text) of ``root/name``."""
    try:
        return ET.canonicalize(_read(root, name).decode(), strip_text=True, with_comments=False).encode()
    except (ET.ParseError, UnicodeDecodeError) as e:
        raise ValueError(f"{root / name}: not an XML file ({e})") from e


def suite_definition() -> list:
    """The standard suite as data: the first SUITE_SAMPLES throws of suite seed 0 (tier, release m and
    velocity m/s to 1e-9, so the last bit of a platform's sine does not count) and their episode seeds."""
    throws = [suite_throw(0, i) for i in range(SUITE_SAMPLES)]
    rounded = [[round(v, 9) for v in (*t.throw.release, *t.throw.velocity)] for t in throws]   # m, m/s
    return [list(TIERS), [[t.tier, r, episode_seed(0, i)] for i, (t, r) in enumerate(zip(throws, rounded))]]


def learning_definition() -> list:
    """The learning state's names, the feature layout, the deciding phases and the decision interval s."""
    return [list(STATE), feature_layout().tolist(), list(DECIDING), DECISION_INTERVAL]


def body_definition() -> list:
    """The bodies and their scaling as data: BODY_RANGE m, the height and mass ranges, the BMI of a body
    given by height, the bundled segment lengths and mass fractions, and the gains' dimensions."""
    b = bodyspec
    return [list(BODY_RANGE), list(b.HEIGHT_RANGE), list(b.MASS_RANGE), b.BMI, b.TEMPLATE, b.MASS_FRACTION,
            b.gains_units()]


def fingerprint(root=ROOT) -> dict:
    """{"sha256": hex digest of all inputs, "inputs": {file name: hex digest}} of the checkout ``root``."""
    root = Path(root)
    inputs = {
        MJCF: digest(_mjcf(root, MJCF)),
        GAINS: digest(_toml(root, GAINS)),
        JOINTS: digest(_toml(root, JOINTS)),
        SUITE: digest(suite_definition()),
        FEATURES: digest(learning_definition()),
        EPISODE: digest(EPISODE_VERSION),
        BODY: digest(body_definition()),
    }
    return {"sha256": digest(inputs), "inputs": inputs}


def check(meta: dict, root=ROOT) -> dict:
    """Whether a policy whose meta is ``meta`` is stale against the checkout ``root``:
    {"stale": bool, "trained_fingerprint": hex or None, "current_fingerprint": hex, "changed": [file names]}.
    A policy without a fingerprint is stale, with every input changed."""
    current = fingerprint(root)
    trained = meta.get("fingerprint") if isinstance(meta.get("fingerprint"), dict) else {}
    before = trained.get("inputs") if isinstance(trained.get("inputs"), dict) else {}
    changed = [name for name, h in current["inputs"].items() if before.get(name) != h]
    return {"stale": trained.get("sha256") != current["sha256"] or bool(changed),
            "trained_fingerprint": trained.get("sha256"), "current_fingerprint": current["sha256"],
            "changed": changed}


def stale_message(report: dict, policy_path, bundled: bool = True) -> str:
    """One line saying that the policy ``policy_path`` is stale (``report`` of ``check``), what changed and
    the command that retrains it (``make policy`` for the bundled policy)."""
    retrain = RETRAIN if bundled else f"python -m sim_core train --out {policy_path}"
    return (f"the policy {policy_path} was trained against other inputs than this checkout's "
            f"(changed: {', '.join(report['changed']) or 'the fingerprint'}); retrain it with `{retrain}`")
