/* The recognizer's LCM channels: what its clients (the teacher, the scene
 * process, the tests) publish requests on and hear results on. Beside the
 * message types, so that a client needs only libhdpmsg's headers, never the
 * recognizer's. Copied into build/lcmtypes/c with the generated headers. */
#ifndef HDPMSG_CHANNELS_H
#define HDPMSG_CHANNELS_H

#define HDPMSG_CH_REQUEST_BOW "HDP_REQUEST_BOW"       /* hdpmsg_request_bow_t, clients -> recognizer */
#define HDPMSG_CH_REQUEST_CLOUD "HDP_REQUEST_CLOUD"   /* hdpmsg_request_cloud_t, clients -> recognizer */
#define HDPMSG_CH_RESULT "HDP_RESULT"                 /* hdpmsg_result_t, one per request */
#define HDPMSG_CH_STATUS_REQUEST "HDP_STATUS_REQUEST" /* hdpmsg_status_request_t */
#define HDPMSG_CH_STATUS "HDP_STATUS"                 /* hdpmsg_model_status_t, one per status request */

#endif
