"""Controllers that misbehave on purpose (test_misbehaving_controllers.py)."""
