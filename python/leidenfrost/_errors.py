"""The package's exceptions."""


class SceneError(ValueError):
    """Bad input: a scene key, a model parameter or an option outside its accepted range.

    The message is the command line's: it names the key (for a scene file, with its line), the
    value given and the accepted range.
    """
