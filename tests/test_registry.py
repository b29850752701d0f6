import pytest

from afc_hil.registry import Registry, UnknownNameError


def test_registry_returns_what_was_registered_and_names_the_unknown():
    reg = Registry("widget")

    @reg.register("a")
    class A:
        pass

    assert reg.get("a") is A
    assert "a" in reg and reg.names() == ["a"]
    with pytest.raises(UnknownNameError, match=r"unknown widget 'b' \(known: a\)"):
        reg.get("b")


def test_registry_refuses_a_second_object_under_one_name():
    reg = Registry("widget")
    reg.register("a")(int)
    with pytest.raises(ValueError, match="registered twice"):
        reg.register("a")(float)


def test_field_types_are_the_resolved_hints_read_once_per_class_and_read_only():
    import dataclasses
    import typing

    from afc_hil.registry import field_types

    @dataclasses.dataclass
    class Params:
        gain: "float"
        limit: "float | None" = None

    hints = field_types(Params)
    assert dict(hints) == typing.get_type_hints(Params) == {"gain": float, "limit": float | None}
    assert field_types(Params) is hints  # not resolved again
    with pytest.raises(TypeError):
        hints["gain"] = int  # shared by every caller: nobody may change it
