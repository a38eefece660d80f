"""Expert datasets: the on-disk format, collection, and (with torch) a ``Dataset``."""

from airl.data.format import DatasetError, DatasetReader, DatasetWriter

__all__ = ["DatasetError", "DatasetReader", "DatasetWriter"]
