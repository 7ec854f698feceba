/* LCM channels of the recognizer. */
#ifndef REC_CHANNELS_H
#define REC_CHANNELS_H

#define REC_CH_REQUEST_BOW "HDP_REQUEST_BOW"       /* hdpmsg_request_bow_t, clients -> recognizer */
#define REC_CH_REQUEST_CLOUD "HDP_REQUEST_CLOUD"   /* hdpmsg_request_cloud_t, clients -> recognizer */
#define REC_CH_RESULT "HDP_RESULT"                 /* hdpmsg_result_t, one per request */
#define REC_CH_STATUS_REQUEST "HDP_STATUS_REQUEST" /* hdpmsg_status_request_t */
#define REC_CH_STATUS "HDP_STATUS"                 /* hdpmsg_model_status_t, one per status request */

#endif
