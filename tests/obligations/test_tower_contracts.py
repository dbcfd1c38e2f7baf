"""The tower builder's callee contracts (kernel/ranking.py through
obligations/contracts.py): proved with the measure "blocks off the table"
(move_to_block: but Block1, and Block1 held over a covered Block2), refused
with a measure that can increase, and refused in a world where a block can
be put back on the block being cleared for ever.  The world here has three
blocks, 2, 5 and 9 (theories/make_tower_builder.py, run for them), so that
each test takes seconds."""

import contextlib
import io
from pathlib import Path

import pytest

from tr_proofs.kernel.ranking import ranked_contract, ranked_progress
from tr_proofs.kernel.oracle import SolverSettings
from tr_proofs.kernel.rules import physics_progress
from tr_proofs.kernel.theorem import Theorem
from tr_proofs.kernel.theory import KernelTheory
from tr_proofs.lang import formula as L
from tr_proofs.logic.theory import load_theory
from tr_proofs.obligations.contracts import measure_for, parse_measure
from tr_proofs.syntax.parser import parse_term

ROOT = Path(__file__).resolve().parents[2]
CORPUS = ROOT.parent / "shared" / "corpus" / "qulog-examples" / "towers__towerBuilder.qlg"
pytestmark = pytest.mark.skipif(not CORPUS.exists(), reason="the corpus is not beside the repository")
BLOCKS = (2, 5, 9)
FAST = SolverSettings(minimise=False)
OFF_TABLE = "for Y: block. bel holding(Y); for Y: block. bel on(Y, _)"
MOVE = ("move_to_block(B1, B2): for Y: block. bel (holding(Y) & not Y = B1); "
        "for Y: block. bel (on(Y, _) & not Y = B1); bel (holding(B1) & on(_, B2))")


def _world(tmp_path, drop=None) -> Path:
    """The generated tower theory for BLOCKS, without the assumption ``drop``."""
    src = (ROOT / "theories" / "make_tower_builder.py").read_text().replace("[2, 5, 9, 6]", "[2, 5, 9]")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(src, "make_tower_builder.py", "exec"), {"__name__": "__main__"})
    text = out.getvalue().replace('import "../../shared/', f'import "{(ROOT.parent / "shared").as_posix()}/')
    lines = [x for x in text.splitlines() if drop is None or not x.startswith(f"assume ({drop})")]
    assert drop is None or len(lines) < len(text.splitlines())
    path = tmp_path / f"tower_{drop or 'all'}.tr"
    path.write_text("\n".join(lines))
    return path


def _modes(kt):
    """put_on_table first, then put_on_block, then pickup: progress by physics."""
    out = [physics_progress(kt, "p_lower", L.Do(parse_term("put_on_table()")), settings=FAST)]
    out += [physics_progress(kt, f"p_stack_{b}", L.Do(parse_term(f"put_on_block({b})")), settings=FAST) for b in BLOCKS]
    out += [physics_progress(kt, f"p_lift_{b}", L.Do(parse_term(f"pickup({b})")), settings=FAST) for b in BLOCKS]
    assert all(isinstance(t, Theorem) for t in out), out
    return out


@pytest.fixture(scope="module")
def tower(tmp_path_factory):
    theory = load_theory(str(_world(tmp_path_factory.mktemp("tower"))))
    kt = KernelTheory.load(theory)
    return theory, kt, _modes(kt)


def test_move_to_block_meets_its_contract_with_the_right_measure(tower):
    theory, kt, modes = tower
    call = parse_term("move_to_block(2, 5)")
    measure = measure_for(theory, parse_measure(theory.program, MOVE), call)
    th = ranked_contract(kt, call, modes, measure, FAST)
    assert isinstance(th, Theorem), th
    assert {"(p_lift_2)", "(p_stack_5)", "(a_pickup)"} <= set(th.labels)


def test_a_measure_that_can_increase_is_refused(tower):
    # all blocks off the table: picking Block1 up from the table raises it
    theory, kt, modes = tower
    call = parse_term("move_to_block(2, 5)")
    measure = measure_for(theory, parse_measure(theory.program, "move_to_block(B1, B2): " + OFF_TABLE), call)
    r = ranked_contract(kt, call, modes, measure, FAST)
    assert not isinstance(r, Theorem) and "(rank)" in r.reason and r.countermodel


def test_unpile_meets_its_contract_and_not_in_a_world_that_puts_blocks_back(tower, tmp_path):
    # the task unpile(2) itself (in makeTower([2, 5, 9]) no block can be on 2 when it is called)
    theory = tower[0]
    call = parse_term("unpile(2)")
    spec = parse_measure(theory.program, "unpile(B): " + OFF_TABLE)
    kt = KernelTheory.load(theory, call)
    modes = _modes(kt)
    th = ranked_contract(kt, call, modes, measure_for(theory, spec, call), FAST)
    assert isinstance(th, Theorem) and "(w_still_5)" in th.labels, th
    # rule 2 of unpile(2) (on(OnBlock, 2) ~> move_to_table(OnBlock)) regresses, with no Spacer
    active = L.Active(call, 2)
    reg = ranked_progress(kt, active, modes, measure_for(theory, spec, call), FAST)
    assert isinstance(reg, Theorem) and reg.formula == L.Always(L.Implies(active, L.Eventually(L.Not(active))))
    # without w_still_5 block 5 may go back onto the pile on block 2 by itself, as often as it likes
    broken = load_theory(str(_world(tmp_path, drop="w_still_5")))
    kt2 = KernelTheory.load(broken, call)
    modes2 = _modes(kt2)
    r = ranked_contract(kt2, call, modes2, measure_for(broken, spec, call), FAST)
    assert not isinstance(r, Theorem) and "(rank)" in r.reason and r.countermodel
    r = ranked_progress(kt2, active, modes2, measure_for(broken, spec, call), FAST)
    assert not isinstance(r, Theorem) and "(rank)" in r.reason
