"""Expert datasets: the on-disk format, collection, and (with torch) a ``Dataset``."""

from airl.data.format import DatasetError, DatasetReader, DatasetWriter, dataset_from_arrays

__all__ = ["DatasetError", "DatasetReader", "DatasetWriter", "dataset_from_arrays"]
