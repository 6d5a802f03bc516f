"""gearbench: gear test-bench measurements and the worm-gear model, from Python.

A thin layer over the shared library libgearbench (cffi, ABI mode): recordings in
and out as numpy arrays, the tach and IAS, TSA and order spectra, the measurement
chain, the transmission error, the model's simulation and modes, and validation
campaigns. Errors are gearbench.Error exceptions carrying the library's message and
code. docs/python.md describes the API, the library lookup and who owns which
array."""
from ._lib import (ffi, lib, library_path, Error, NoMemoryError, InvalidError, DataError,
                   NoInputError, CantCreateError, IOFailureError, ConfigError, NotFoundError,
                   SolverError, UnstableError, CheckError, NotImplementedFeatureError, BusyError,
                   CancelledError, CODES, CODE_NAMES)
from ._lib import (GB_OK, GB_ENOMEM, GB_EINVAL, GB_EDATA, GB_ENOINPUT, GB_ECANTCREAT, GB_EIO,
                   GB_ECONFIG, GB_ENOTFOUND, GB_ESOLVER, GB_EUNSTABLE, GB_ECHECK, GB_ENOTIMPL,
                   GB_EBUSY, GB_ECANCELLED)
from .recording import Recording, Channel, read, FORMATS
from .analysis import (Tach, IAS, tach, ias, tsa_compute, order_spectrum, chain, ChainResult,
                       ChainChannel, tsa, orders, synthesize_pulses)
from .te import te, TEResult
from .model import Params, default_params_path, simulate, modes, Mode, statics, Statics
from .validate import validate, Validation

__version__ = "0.1.0"

__all__ = [
    "ffi", "lib", "library_path", "CODES", "CODE_NAMES",
    "Error", "NoMemoryError", "InvalidError", "DataError", "NoInputError", "CantCreateError",
    "IOFailureError", "ConfigError", "NotFoundError", "SolverError", "UnstableError", "CheckError",
    "NotImplementedFeatureError", "BusyError", "CancelledError",
    "GB_OK", "GB_ENOMEM", "GB_EINVAL", "GB_EDATA", "GB_ENOINPUT", "GB_ECANTCREAT", "GB_EIO",
    "GB_ECONFIG", "GB_ENOTFOUND", "GB_ESOLVER", "GB_EUNSTABLE", "GB_ECHECK", "GB_ENOTIMPL",
    "GB_EBUSY", "GB_ECANCELLED",
    "Recording", "Channel", "read", "FORMATS",
    "Tach", "IAS", "tach", "ias", "tsa_compute", "order_spectrum", "chain", "ChainResult",
    "ChainChannel", "tsa", "orders", "synthesize_pulses",
    "te", "TEResult",
    "Params", "default_params_path", "simulate", "modes", "Mode", "statics", "Statics",
    "validate", "Validation",
]
