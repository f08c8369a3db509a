"""The article's Deep Q-Network, as plain PyTorch + Gymnasium modules.

Nothing in this package imports `palace`, Textual or any UI code: it can be used on its own.
"""
