"""The typed render context of the firmware templates (codegen/context.py).

* the fields of FloatContext / FixedContext are exactly the names the templates of that type
  read (jinja2.meta), and the fields of each row type exactly the attributes the templates
  read on it, so a renamed field or template variable is caught;
* every field is documented;
* a template reading a name or attribute that is not a field fails at render time
  (StrictUndefined), and a context with a missing, unknown or mistyped field cannot be built.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import jinja2
import pytest
from jinja2 import meta, nodes

from flutterquell.codegen import context as cx
from flutterquell.codegen.generate import build_context, load_design, load_ranges
from flutterquell.codegen.render import FORWARD_TEMPLATE, FORWARD_VARS, environment, template_paths

REPO = Path(__file__).resolve().parent.parent
DUAL = REPO / "firmware_c" / "generated" / "paper-dual"
CONTEXT_OF = {"double": cx.FloatContext, "float": cx.FloatContext, "fixed": cx.FixedContext}


def _templates(numeric_type: str) -> list:
    """Every template rendered for ``numeric_type``, with the ones they import or include."""
    todo = list(template_paths(numeric_type).values()) + [FORWARD_TEMPLATE]
    seen: list = []
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.append(name)
        todo += [r for r in meta.find_referenced_templates(_parse(name)) if r is not None]
    return seen


def _parse(name: str):
    env = environment()
    return env.parse(env.loader.get_source(env, name)[0])


def _template_fields(ctx_type) -> set:
    return {f.name for f in dataclasses.fields(ctx_type) if not f.metadata[cx.NOT_TEMPLATE]}


@pytest.fixture(scope="module")
def contexts():
    """The contexts of paper-dual's committed design for the three numeric types."""
    design, sha = load_design(DUAL)
    ranges = load_ranges(DUAL / "firmware-fixed")
    return {t: build_context(design, sha, t, None, ranges if t == "fixed" else None)
            for t in ("double", "float", "fixed")}


@pytest.mark.parametrize("numeric_type", ["double", "fixed"])
def test_context_fields_are_exactly_the_names_the_templates_read(numeric_type):
    used = set()
    for name in _templates(numeric_type):
        used |= meta.find_undeclared_variables(_parse(name))
    fields = _template_fields(CONTEXT_OF[numeric_type])
    assert not fields & set(FORWARD_VARS)
    assert used - fields - set(FORWARD_VARS) == set(), "template names without a context field"
    assert fields - used == set(), "context fields no template reads"


def _walk(node, numeric_type: str, out: dict, loops: dict) -> None:
    """Collect {context field: attributes read on its loop variable}; ``{% if real == 'fixed' %}``
    is resolved for ``numeric_type`` (the one branch that depends on the type)."""
    if isinstance(node, nodes.If) and isinstance(node.test, nodes.Compare) \
            and isinstance(node.test.expr, nodes.Name) and node.test.expr.name == "real":
        op = node.test.ops[0]
        assert op.op == "eq" and isinstance(op.expr, nodes.Const), "unexpected test on real"
        taken = node.body if (numeric_type == op.expr.value) else node.else_
        for child in taken:
            _walk(child, numeric_type, out, loops)
        return
    if isinstance(node, nodes.For) and isinstance(node.iter, nodes.Name) and isinstance(node.target, nodes.Name):
        inner = {**loops, node.target.name: node.iter.name}
        out.setdefault(node.iter.name, set())
        for child in node.body + node.else_:
            _walk(child, numeric_type, out, inner)
        return
    if isinstance(node, nodes.Getattr) and isinstance(node.node, nodes.Name) and node.node.name in loops:
        out[loops[node.node.name]].add(node.attr)
    for child in node.iter_child_nodes():
        _walk(child, numeric_type, out, loops)


@pytest.mark.parametrize("numeric_type", ["double", "fixed"])
def test_row_fields_are_exactly_the_attributes_the_templates_read(numeric_type):
    ctx_type = CONTEXT_OF[numeric_type]
    read: dict = {}
    for name in _templates(numeric_type):
        _walk(_parse(name), numeric_type, read, {})
    row_fields = {f.name for f in dataclasses.fields(ctx_type) if cx.row_type(ctx_type, f.name)}
    fixed_rows = {"tv_u_ref", "tv_volts_ref", "tv_i_ref"} if numeric_type == "fixed" else set()
    assert row_fields == {"sensors", "patches", "shunts", "ctl_tables", "sched_tables", "tv_y", "tv_u", "tv_volts",
                          "tv_v", "tv_i"} | fixed_rows
    for field in row_fields:
        row = cx.row_type(ctx_type, field)
        assert read.get(field) == {f.name for f in dataclasses.fields(row)}, (field, row.__name__)


def test_every_field_is_documented():
    types = [t for t in vars(cx).values() if isinstance(t, type) and dataclasses.is_dataclass(t)]
    assert len(types) == 12            # 9 row types, 3 contexts
    for t in types:
        for f in dataclasses.fields(t):
            assert len(f.metadata.get("doc", "")) > 10, f"{t.__name__}.{f.name}"


def test_contexts_are_the_typed_ones(contexts):
    assert type(contexts["double"]) is cx.FloatContext and type(contexts["fixed"]) is cx.FixedContext
    assert all(type(r) is cx.FixedSensorRow for r in contexts["fixed"].sensors)
    assert all(type(r) is cx.SensorRow for r in contexts["float"].sensors)
    assert contexts["float"].real == "float" and contexts["double"].nx_int == 28


@pytest.mark.parametrize("text", ["{{ no_such_name }}", "{{ sensors[0].frac_macro }}",
                                  "{% for s in shunts %}{{ s.shifts }}{% endfor %}",
                                  "{% if sensors[0].bogus %}x{% endif %}"])
def test_a_name_that_is_not_a_field_fails_at_render_time(contexts, text):
    # frac_macro and shifts are fields of the fixed-point rows only: reading them in a
    # floating-point template is an error, not an empty string
    with pytest.raises(jinja2.UndefinedError):
        environment().from_string(text).render(contexts["double"].template_vars())
    assert environment().from_string("{{ sensors[0].frac_macro }}").render(contexts["fixed"].template_vars())


def test_a_context_cannot_be_mutated_or_built_wrong(contexts):
    ctx = contexts["double"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        ctx.prefix = "other"
    with pytest.raises(TypeError, match="nx_int"):
        dataclasses.replace(ctx, nx_int="28")             # a str for an int field
    with pytest.raises(TypeError, match="sensors"):
        dataclasses.replace(ctx, sensors=[{"macro": "X", "index": "0u", "comment": ""}])   # a dict row
    with pytest.raises(TypeError):
        dataclasses.replace(ctx, no_such_field=1)
    with pytest.raises(TypeError, match="real"):
        dataclasses.replace(ctx, real="fixed")
    kw = {f.name: getattr(ctx, f.name) for f in dataclasses.fields(ctx) if f.name != "tv_rtol"}
    with pytest.raises(TypeError, match="tv_rtol"):
        cx.FloatContext(**kw)                             # a missing field
    assert isinstance(dataclasses.replace(ctx, header=["a", "b"]).header, tuple)   # lists are stored as tuples
