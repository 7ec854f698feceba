/* The one logging call of the runtime's processes: a time-stamped line on
 * stderr. Library code never logs; it hands text to a rec_log_fn that a
 * process's main points here. */
#ifndef RT_LOG_H
#define RT_LOG_H

void rt_log_init(const char *process);
void rt_log(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
/* rt_log as a rec_log_fn (user ignored). */
void rt_log_sink(void *user, const char *msg);

#endif
