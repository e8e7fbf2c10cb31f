#include "capture/tag_detector.h"
