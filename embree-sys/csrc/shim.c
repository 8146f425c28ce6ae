#include "shim.h"

#if defined(__x86_64__) || defined(__i386__) || defined(_M_X64) || defined(_M_IX86)
#  include <pmmintrin.h>
#  include <xmmintrin.h>
#  define EMBREE_SYS_X86 1
#endif

void embree_sys_init_intersect_arguments(struct RTCIntersectArguments* args)
{
  rtcInitIntersectArguments(args);
}

void embree_sys_init_occluded_arguments(struct RTCOccludedArguments* args)
{
  rtcInitOccludedArguments(args);
}

void embree_sys_init_ray_query_context(struct RTCRayQueryContext* context)
{
  rtcInitRayQueryContext(context);
}

void embree_sys_set_flush_denormals(void)
{
#if defined(EMBREE_SYS_X86)
  _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
  _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
#endif
}

int embree_sys_flush_denormals_enabled(void)
{
#if defined(EMBREE_SYS_X86)
  return _MM_GET_FLUSH_ZERO_MODE() == _MM_FLUSH_ZERO_ON
      && _MM_GET_DENORMALS_ZERO_MODE() == _MM_DENORMALS_ZERO_ON;
#else
  return 0;
#endif
}
