"""Functions behind `predict` prompts, one module per room.

Each is called with no arguments, runs real project code, and returns the value the learner
must predict (a number, a string, or a shape as a tuple of ints). Keep each under ~0.5 s.
"""
