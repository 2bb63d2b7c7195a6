"""The diagram check refuses every wiring problem at once and names it."""

import pytest
from mock_blocks import Add, Clock, Constant, Delay, Gain, Integrator

from cosim_formation.errors import DiagramError
from cosim_formation.master import Block, Diagram, Port


def test_feedthrough_loop_is_refused_with_its_whole_path():
    d = Diagram().add(Gain("a", 1.0), Gain("b", 1.0))
    d.connect("a.y", "b.u").connect("b.y", "a.u")
    with pytest.raises(DiagramError) as exc:
        d.check()
    assert "a.y -> b.u -> b.y -> a.u" in str(exc.value)


def test_three_block_loop_and_self_loop_are_both_named():
    d = Diagram().add(Clock("c"), Add("s"), Gain("g1", 2.0), Gain("g2", 3.0), Gain("me", 1.0))
    d.connect("c.y", "s.a").connect("s.y", "g1.u").connect("g1.y", "g2.u")
    d.connect("g2.y", "s.b").connect("me.y", "me.u")
    with pytest.raises(DiagramError) as exc:
        d.check()
    msg = str(exc.value)
    assert "s.y -> g1.u -> g1.y -> g2.u -> g2.y -> s.b" in msg
    assert "me.y -> me.u" in msg


def test_a_delay_breaks_the_loop():
    d = Diagram().add(Gain("a", 1.0), Delay("z"))
    d.connect("a.y", "z.u").connect("z.y", "a.u")
    wiring = d.check()
    assert [b.name for b in wiring.blocks] == ["z", "a"]


def test_all_problems_are_reported_together():
    d = Diagram()
    d.add(Clock("c"), Clock("c"), Gain("g", 1.0), Gain("h", 1.0), Gain("w", 1.0, unit_in="m"),
          Gain("v", 1.0, shape=(3,)), Add("s"))
    d.connect("c.y", "g.u")
    d.connect("c.y", "g.u")          # wired twice
    d.connect("c.nope", "h.u")       # unknown output
    d.connect("c.y", "ghost.u")      # unknown block
    d.connect("g.u", "s.a")          # an input used as a source
    d.connect("c.y", "w.u")          # unit mismatch s -> m
    d.connect("c.y", "v.u")          # shape mismatch () -> (3,)
    d.connect("c.y", "s.nope")       # unknown input
    with pytest.raises(DiagramError) as exc:
        d.check()
    msg = str(exc.value)
    assert "duplicate block name 'c'" in msg
    assert "input g.u is wired twice: from c.y and from c.y" in msg
    assert "source c.nope: block 'c' has no output 'nope'" in msg
    assert "no block 'ghost'" in msg
    assert "g.u is an input" in msg
    assert "unit mismatch c.y -> w.u: output unit 's', input unit 'm'" in msg
    assert "shape mismatch c.y -> v.u: output shape (), input shape (3,)" in msg
    assert "destination s.nope: block 's' has no input 'nope'" in msg
    for unwired in ("h.u", "s.a", "s.b"):
        assert f"input {unwired} is not wired" in msg


def test_unit_tuples_and_any_unit_ports():
    class Vec(Block):
        def __init__(self, name, unit):
            super().__init__(name, outputs=[Port("y", (2,), unit)])

    class Sink(Block):
        def __init__(self, name, unit):
            super().__init__(name, inputs=[Port("u", (2,), unit)])

    ok = Diagram().add(Vec("a", ("m", "m/s")), Sink("b", ("m", "m/s")), Sink("c", None))
    ok.connect("a.y", "b.u").connect("a.y", "c.u")
    ok.check()
    bad = Diagram().add(Vec("a", ("m", "m/s")), Sink("b", "m"))
    bad.connect("a.y", "b.u")
    with pytest.raises(DiagramError, match=r"unit mismatch a\.y -> b\.u"):
        bad.check()


def test_feedthrough_order_follows_wiring_not_insertion():
    d = Diagram().add(Gain("g3", 1.0), Gain("g2", 1.0), Gain("g1", 1.0), Clock("c"))
    d.connect("g2.y", "g3.u").connect("g1.y", "g2.u").connect("c.y", "g1.u")
    assert [b.name for b in d.check().blocks] == ["c", "g1", "g2", "g3"]


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Port("a.b"), "not an identifier"),
        (lambda: Port("a", (2,), ("m",)), "1 units given for shape"),
        (lambda: Integrator("i", period=0), "period must be a whole number"),
        (lambda: Block("b", inputs=[Port("u")], feedthrough=["v"]), "feedthrough names"),
        (lambda: Block("b", outputs=[Port("y"), Port("y")]), "two outputs named 'y'"),
        (lambda: Constant("bad name", 1.0), "not an identifier"),
    ],
)
def test_bad_block_definitions(make, match):
    with pytest.raises(DiagramError, match=match):
        make()
