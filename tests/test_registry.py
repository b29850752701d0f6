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
