#include "capture/corner_refine.h"
