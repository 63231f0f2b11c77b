"""The analysis layer's one exception."""


class AnalysisError(ValueError):
    """A Dataset or parameter the analysis cannot use; the message says what is wrong."""


__all__ = ["AnalysisError"]
