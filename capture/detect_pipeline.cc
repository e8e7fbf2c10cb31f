#include "capture/detect_pipeline.h"
