"""Tree value types (Definition 2.3): validation, access, text form, plotting."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import pytest

from hierstl.sets import Approximation, Polytope, PolytopeUnion
from hierstl.ttlt import Operator, OperatorKind, Tube, is_empty_set
from hierstl.ttlt.tree import is_whole_space, whole_space

E = Approximation.EXACT
P = PolytopeUnion((Polytope.box([0, 0], [1, 1]),), 2)


def test_definition_2_3_validation():
    with pytest.raises(ValueError, match="non-empty tuple"):
        Tube("x", (), E)
    with pytest.raises(ValueError, match="exactly one set"):
        Tube("x", (P, P), E, constant=True)
    leaf = Tube("S", (P,), E, constant=True)
    with pytest.raises(ValueError, match="exactly two"):
        Operator(OperatorKind.UNTIL, (leaf,), (0, 3))
    with pytest.raises(ValueError, match="needs an interval"):
        Operator(OperatorKind.EVENTUALLY, (leaf,))
    with pytest.raises(ValueError, match="at least one"):
        Operator(OperatorKind.AND, ())


def test_access_and_activation():
    seqA, seqB = (P, P), (P, None)
    t = Tube("G", seqA, E, time_base="relative", by_activation=((3, seqA), (4, seqB)))
    # one type, no sentinels: None is the whole space, a polytope a one-piece union, and a
    # step outside the stored range the empty union
    whole, piece = t.at(1, activation=4), t.at(1, activation=3)
    assert whole is whole_space(2) and is_whole_space(whole) and not is_empty_set(whole)
    assert piece is P
    box = P.pieces[0]
    u = Tube("F", (box, box), E)
    assert isinstance(u.at(0), PolytopeUnion) and u.at(0).pieces == (box,)
    assert u.at(1) is u.at(0)  # a shared set stays one object
    outside = t.at(5)
    assert isinstance(outside, PolytopeUnion) and outside.pieces == () and outside.dim == 2
    assert is_empty_set(outside) and t.pieces(5) == 0 and t.pieces(1, activation=4) is None
    assert all(isinstance(s, PolytopeUnion) for _, seq in t.by_activation for s in seq)
    with pytest.raises(KeyError, match="activation step 9"):
        t.at(0, activation=9)
    c = Tube("S", (P,), E, constant=True)
    assert c.at(1000) is P and c.is_leaf
    with pytest.raises(TypeError, match="Tube 'x': a tube set is a PolytopeUnion"):
        Tube("x", (P, "empty"), E)
    with pytest.raises(ValueError, match="every set is None: pass dim"):
        Tube("x", (None,), E)
    assert Tube("x", (None,), E, dim=3).at(0) is whole_space(3)


def test_text_form_of_section5_tree_shows_structure():
    from hierstl.examples import section5

    tree = section5().initialize()
    text = str(tree)
    for part in ("tTLT on the abstract system", "guarantee:", "└─ ∧", "F [0,70] steps = [0,35]",
                 "G [0,10] steps = [0,5]", "F [100,150] steps = [50,75]",
                 "activations 0…70", "pieces@k 0:", "EXACT"):
        assert part in text, part
    labels = [t.label for t in tree.tubes()]
    assert "S1 >= 0.6" in labels and tree.find("S2 >= 0.6").is_leaf
    with pytest.raises(KeyError, match="no tube labelled"):
        tree.find("nope")


def test_plot_any_tube_at_any_step(small_tree):
    import matplotlib.pyplot as plt

    task = small_tree.plan.tasks[0]
    ax = task.tube.plot(2)
    assert ax.get_title().endswith("k=2")
    ax = task.inner.plot(1, activation=task.inner.activations[0])
    assert "s=1" in ax.get_title()
    with pytest.raises(ValueError, match="stores no set"):
        task.tube.plot(99)
    plt.close("all")
