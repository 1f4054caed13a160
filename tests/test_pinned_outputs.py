"""The package's outputs are the ones pinned in tests/data/pinned/<stack>.json, bit for bit.

The pins were written by ``tests/data/make_pinned_outputs.py`` (first before the package was reorganised
into layers); this test recomputes every entry, so a move, rename or clean-up that changes a single digit
of a CLI result or of a kernel's force fails here. Bits belong to one numerical stack: on a stack with no
pin of its own the test is skipped, naming the stack.
"""

import importlib.util
import json
import os

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location("make_pinned_outputs",
                                              os.path.join(HERE, "data", "make_pinned_outputs.py"))
pinned = importlib.util.module_from_spec(spec)
spec.loader.exec_module(pinned)

if not os.path.exists(pinned.PINNED):
    pytest.skip(f"no pin for this numerical stack ({pinned.stack_key()}); make one with "
                "tests/data/make_pinned_outputs.py", allow_module_level=True)
with open(pinned.PINNED) as fh:
    EXPECTED = json.load(fh)


def test_kernel_forces_and_energies_are_the_pinned_bits():
    assert pinned.kernel_outputs() == EXPECTED["kernels"]


@pytest.mark.slow
def test_cli_json_results_are_the_pinned_bits(tmp_path):
    got = pinned.cli_outputs(str(tmp_path))
    for name in pinned.CLI_CALLS:
        expected = EXPECTED["cli"][name]
        unpinned = set(pinned.ADDED_SINCE_PIN.get(name, ())) - set(expected)
        assert {k: v for k, v in got[name].items() if k not in unpinned} == expected, name
