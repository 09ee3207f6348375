import types

import nipath


def test_exported_members_are_exact():
    # every public name is in __all__, apart from submodules imported as a side effect
    public = {
        name
        for name, value in vars(nipath).items()
        if not name.startswith("_")
        and (not isinstance(value, types.ModuleType) or name in nipath.__all__)
    }
    assert sorted(set(nipath.__all__) - {"__version__"}) == sorted(public)


def test_input_error_is_a_value_error():
    assert issubclass(nipath.InputError, ValueError)
    assert issubclass(nipath.InputError, nipath.NipathError)
