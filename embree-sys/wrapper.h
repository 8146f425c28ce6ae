/* The headers bindgen reads: Embree 4's public API and embree-sys's C shim. */
#include <embree4/rtcore.h>
#include "csrc/shim.h"
