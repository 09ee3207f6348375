import nipath


def test_exported_members_are_exact():
    public = sorted(
        name
        for name in vars(nipath)
        if not name.startswith("_")
        and name
        not in {
            "api",
            "cli",
            "collision",
            "errors",
            "geometry",
            "pieces",
            "planner",
            "priority",
            "problem",
            "search",
            "smoothing",
            "thesis",
            "visibility",
        }
    )
    assert sorted(set(nipath.__all__) - {"__version__"}) == public


def test_input_error_is_a_value_error():
    assert issubclass(nipath.InputError, ValueError)
    assert issubclass(nipath.InputError, nipath.NipathError)
