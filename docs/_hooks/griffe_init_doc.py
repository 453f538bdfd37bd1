"""griffe extension: pick up constructor docstrings that the source assigns after the class,

    Contact.__init__.__doc__ = \"\"\"**Arguments:** ...\"\"\"

(equinox writes `__init__` from the fields, so there is no `def __init__` to carry them). For each
such assignment the class gets an `__init__` with that docstring and one parameter per field
(annotated class attribute, in order, with its default), which `merge_init_into_class` then shows
as the class's signature and documentation. Static analysis only: nothing is imported."""

import ast
import inspect

import griffe


def _default(value: ast.expr | None) -> str | None:
    """The default of a field: the `default=` of an `eqx.field(...)`/`dataclasses.field(...)` call,
    else the value itself; None when there is none."""
    if value is None:
        return None
    if isinstance(value, ast.Call) and getattr(value.func, "attr", getattr(value.func, "id", "")) == "field":
        for keyword in value.keywords:
            if keyword.arg == "default":
                return ast.unparse(keyword.value)
        return None
    return ast.unparse(value)


def _fields(node: ast.ClassDef) -> list[griffe.Parameter]:
    params = [griffe.Parameter("self", kind=griffe.ParameterKind.positional_or_keyword)]
    for statement in node.body:
        if not (isinstance(statement, ast.AnnAssign) and isinstance(statement.target, ast.Name)):
            continue
        annotation = ast.unparse(statement.annotation)
        if annotation.startswith(("ClassVar", "typing.ClassVar")):
            continue
        params.append(
            griffe.Parameter(
                statement.target.id,
                annotation=annotation,
                kind=griffe.ParameterKind.positional_or_keyword,
                default=_default(statement.value),
            )
        )
    return params


class InitDocAssignments(griffe.Extension):
    def on_module_members(self, *, node, mod, agent, **kwargs):
        if not isinstance(node, ast.Module):
            return
        classes = {n.name: n for n in node.body if isinstance(n, ast.ClassDef)}
        for statement in node.body:
            if not (isinstance(statement, ast.Assign) and len(statement.targets) == 1):
                continue
            target, value = statement.targets[0], statement.value
            if not (
                isinstance(target, ast.Attribute)
                and target.attr == "__doc__"
                and isinstance(target.value, ast.Attribute)
                and target.value.attr == "__init__"
                and isinstance(target.value.value, ast.Name)
                and isinstance(value, ast.Constant)
                and isinstance(value.value, str)
            ):
                continue
            name = target.value.value.id
            cls = mod.members.get(name)
            if not isinstance(cls, griffe.Class) or name not in classes:
                continue
            text = inspect.cleandoc(value.value)
            docstring = griffe.Docstring(text, lineno=statement.lineno, endlineno=statement.end_lineno)
            if "__init__" in cls.members:
                cls.members["__init__"].docstring = docstring
                docstring.parent = cls.members["__init__"]
                continue
            init = griffe.Function(
                "__init__",
                lineno=statement.lineno,
                endlineno=statement.end_lineno,
                parameters=griffe.Parameters(*_fields(classes[name])),
                docstring=docstring,
            )
            cls.set_member("__init__", init)
