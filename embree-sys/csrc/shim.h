/* embree-sys's C shim: out-of-line copies of Embree's header-inline helpers, which have no
 * symbol in libembree4 (RTC_FORCEINLINE is C99 `inline`, not `static inline`, so bindgen's
 * wrap_static_fns skips them), and the MXCSR flush-to-zero / denormals-are-zero switch that
 * Embree asks every tracing thread to set. */
#pragma once

#include <embree4/rtcore.h>

#ifdef __cplusplus
extern "C" {
#endif

/* rtcInitIntersectArguments, out of line. */
void embree_sys_init_intersect_arguments(struct RTCIntersectArguments* args);

/* rtcInitOccludedArguments, out of line. */
void embree_sys_init_occluded_arguments(struct RTCOccludedArguments* args);

/* rtcInitRayQueryContext, out of line. */
void embree_sys_init_ray_query_context(struct RTCRayQueryContext* context);

/* Sets flush-to-zero and denormals-are-zero in the calling thread's MXCSR (x86 only; a no-op
 * elsewhere). */
void embree_sys_set_flush_denormals(void);

/* 1 where the calling thread has both flush-to-zero and denormals-are-zero set (always 0 off
 * x86). */
int embree_sys_flush_denormals_enabled(void);

#ifdef __cplusplus
}
#endif
