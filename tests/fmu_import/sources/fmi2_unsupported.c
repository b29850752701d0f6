/* The FMI 2 functions a toy FMU does not support: each is exported (an importer such as
 * fmpy binds every name when it loads the library) and returns Error if called. The
 * standard's header is not included: only the symbols matter, never the arguments. */

#define UNSUPPORTED(name) long name(void) { return 3; /* Error */ }

UNSUPPORTED(fmi2CancelStep)
UNSUPPORTED(fmi2DeSerializeFMUstate)
UNSUPPORTED(fmi2FreeFMUstate)
UNSUPPORTED(fmi2GetBooleanStatus)
UNSUPPORTED(fmi2GetDirectionalDerivative)
UNSUPPORTED(fmi2GetFMUstate)
UNSUPPORTED(fmi2GetIntegerStatus)
UNSUPPORTED(fmi2GetRealOutputDerivatives)
UNSUPPORTED(fmi2GetRealStatus)
UNSUPPORTED(fmi2GetStatus)
UNSUPPORTED(fmi2GetStringStatus)
UNSUPPORTED(fmi2SerializeFMUstate)
UNSUPPORTED(fmi2SerializedFMUstateSize)
UNSUPPORTED(fmi2SetFMUstate)
UNSUPPORTED(fmi2SetRealInputDerivatives)
