/* cfk-ros2-client: what a ROS 2 node of the plant does with a cfk cell, built from ROS 2's own
 * message definitions (msg/, transcribed from ROS 2 Humble's geometry_msgs, sensor_msgs, std_msgs
 * and builtin_interfaces), cfk's published cfk_msgs/ArmStatus and Cyclone DDS's C API and idlc —
 * and nothing of cfk's code. It sends each arm a PoseStamped target, reads the arm's status until
 * the tool is at the target, and reads the robot's joint states. Cyclone's configuration comes
 * from CYCLONEDDS_URI, as for any Cyclone application (a ROS 2 node's included).
 *
 * Exit 0: every arm reached its target; 1: one did not (or no controller listened) within the
 * timeout, said on stderr; 2: a bad command line. --summary writes what it read as JSON. */

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <dds/dds.h>

#include "cfk_msgs/msg/ArmStatus.h"
#include "geometry_msgs/msg/PoseStamped.h"
#include "sensor_msgs/msg/JointState.h"

#define MAX_ARMS 4
#define MAX_GOALS 8
#define MAX_NAME 64
#define MAX_JOINT_SETS 8
#define JOINTS 7

static const char* usage =
    "usage: cfk-ros2-client --target ARM X Y Z QX QY QZ QW [--target ...] [--robot K] [--namespace NS]\n"
    "                       [--domain D] [--tolerance M] [--timeout S] [--summary FILE]\n"
    "Sends each ARM of robot K (default 0) a geometry_msgs/PoseStamped target in the world frame on\n"
    "rt/NS/robot_K/ARM/target (NS default cfk), then reads rt/NS/robot_K/ARM/status\n"
    "(cfk_msgs/ArmStatus) until the tool is within M (default 0.01 m) and 0.05 rad of it, and\n"
    "rt/NS/robot_K/joint_states (sensor_msgs/JointState). An arm given several targets is sent\n"
    "each when its status says the one before is reached (up to 8). Timeout default 60 s.\n";

struct arm {
  char name[MAX_NAME];
  double pose[MAX_GOALS][7]; /* x y z qx qy qz qw, one goal after the other */
  int goals, goal;           /* how many, and the one being followed */
  dds_entity_t writer, reader;
  int statuses, reached;
  double reached_after_s;
  cfk_msgs_msg_dds__ArmStatus_ last;
  char planner[32], fault[48], status_arm[MAX_NAME];
};

struct joint_set {
  char first[MAX_NAME];
  int count;
  char names[JOINTS][MAX_NAME];
  double position[JOINTS];
};

static int bad_usage(const char* what) {
  fprintf(stderr, "cfk-ros2-client: error: %s\n%s", what, usage);
  return 2;
}

static int number(const char* text, double* out) {
  char* end = NULL;
  *out = strtod(text, &end);
  return end != text && *end == '\0' && isfinite(*out);
}

static dds_entity_t topic(dds_entity_t participant, const dds_topic_descriptor_t* type, const char* ns, int robot,
                          const char* arm, const char* leaf) {
  char name[256];
  if (arm)
    snprintf(name, sizeof name, "rt/%s/robot_%d/%s/%s", ns, robot, arm, leaf);
  else
    snprintf(name, sizeof name, "rt/%s/robot_%d/%s", ns, robot, leaf);
  const dds_entity_t t = dds_create_topic(participant, type, name, NULL, NULL);
  if (t < 0) fprintf(stderr, "cfk-ros2-client: error: topic %s: %s\n", name, dds_strretcode(t));
  return t;
}

static double seconds_since(dds_time_t t0) { return 1e-9 * (double)(dds_time() - t0); }

/* The arm's current goal as a PoseStamped in the world frame; 0 on success. */
static int send_goal(const struct arm* a) {
  const double* g = a->pose[a->goal];
  geometry_msgs_msg_dds__PoseStamped_ p;
  memset(&p, 0, sizeof p);
  const dds_time_t now = dds_time();
  p.header.stamp.sec = (int32_t)(now / DDS_NSECS_IN_SEC);
  p.header.stamp.nanosec = (uint32_t)(now % DDS_NSECS_IN_SEC);
  p.header.frame_id = "world";
  p.pose.position.x = g[0];
  p.pose.position.y = g[1];
  p.pose.position.z = g[2];
  p.pose.orientation.x = g[3];
  p.pose.orientation.y = g[4];
  p.pose.orientation.z = g[5];
  p.pose.orientation.w = g[6];
  const dds_return_t rc = dds_write(a->writer, &p);
  if (rc != DDS_RETCODE_OK) {
    fprintf(stderr, "cfk-ros2-client: error: cannot send the target of %s: %s\n", a->name, dds_strretcode(rc));
    return 1;
  }
  printf("cfk-ros2-client: sent %s target %d of %d: (%.3f, %.3f, %.3f) m, (x %.3f, y %.3f, z %.3f, w %.3f)\n", a->name,
         a->goal + 1, a->goals, g[0], g[1], g[2], g[3], g[4], g[5], g[6]);
  return 0;
}

int main(int argc, char** argv) {
  struct arm arms[MAX_ARMS];
  int num_arms = 0, robot = 0, domain = 0;
  const char* ns = "cfk";
  const char* summary = NULL;
  double tolerance = 0.01, timeout = 60.0;
  memset(arms, 0, sizeof arms);
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    double v = 0.0;
    if (strcmp(a, "--help") == 0) {
      fputs(usage, stdout);
      return 0;
    } else if (strcmp(a, "--target") == 0) {
      if (i + 8 >= argc) return bad_usage("--target needs ARM X Y Z QX QY QZ QW");
      const char* name = argv[++i];
      int n = 0;
      while (n < num_arms && strcmp(arms[n].name, name) != 0) ++n;
      if (n == MAX_ARMS) return bad_usage("at most 4 arms");
      if (n == num_arms) snprintf(arms[num_arms++].name, MAX_NAME, "%s", name);
      struct arm* t = &arms[n];
      if (t->goals == MAX_GOALS) return bad_usage("at most 8 targets per arm");
      for (int k = 0; k < 7; ++k)
        if (!number(argv[++i], &t->pose[t->goals][k])) return bad_usage("--target: a pose value is not a finite number");
      ++t->goals;
    } else if (i + 1 >= argc) {
      return bad_usage("an option lacks its value");
    } else if (strcmp(a, "--robot") == 0 && number(argv[i + 1], &v) && v >= 0 && v < 233) {
      robot = (int)v, ++i;
    } else if (strcmp(a, "--domain") == 0 && number(argv[i + 1], &v) && v >= 0 && v <= 232) {
      domain = (int)v, ++i;
    } else if (strcmp(a, "--namespace") == 0) {
      ns = argv[++i];
    } else if (strcmp(a, "--tolerance") == 0 && number(argv[i + 1], &v) && v > 0) {
      tolerance = v, ++i;
    } else if (strcmp(a, "--timeout") == 0 && number(argv[i + 1], &v) && v > 0) {
      timeout = v, ++i;
    } else if (strcmp(a, "--summary") == 0) {
      summary = argv[++i];
    } else {
      return bad_usage("unknown option or bad value");
    }
  }
  if (num_arms == 0) return bad_usage("give at least one --target");

  const dds_entity_t participant = dds_create_participant((dds_domainid_t)domain, NULL, NULL);
  if (participant < 0) {
    fprintf(stderr, "cfk-ros2-client: error: no DDS participant: %s\n", dds_strretcode(participant));
    return 1;
  }
  /* A ROS 2 node's default QoS: reliable, volatile (keep last 1 suffices for a goal). */
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  for (int i = 0; i < num_arms; ++i) {
    const dds_entity_t tt = topic(participant, &geometry_msgs_msg_dds__PoseStamped__desc, ns, robot, arms[i].name, "target");
    const dds_entity_t st = topic(participant, &cfk_msgs_msg_dds__ArmStatus__desc, ns, robot, arms[i].name, "status");
    if (tt < 0 || st < 0) return 1;
    arms[i].writer = dds_create_writer(participant, tt, qos, NULL);
    arms[i].reader = dds_create_reader(participant, st, qos, NULL);
  }
  dds_qos_t* joint_qos = dds_create_qos();
  dds_qset_reliability(joint_qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(joint_qos, DDS_HISTORY_KEEP_LAST, 16);
  const dds_entity_t jt = topic(participant, &sensor_msgs_msg_dds__JointState__desc, ns, robot, NULL, "joint_states");
  if (jt < 0) return 1;
  const dds_entity_t joint_reader = dds_create_reader(participant, jt, joint_qos, NULL);

  /* Wait for the controller's target reader, then send each target once (a goal, not a stream). */
  const dds_time_t t0 = dds_time();
  for (int i = 0; i < num_arms; ++i) {
    dds_publication_matched_status_t m;
    while (dds_get_publication_matched_status(arms[i].writer, &m) == DDS_RETCODE_OK && m.current_count == 0) {
      if (seconds_since(t0) > timeout) {
        fprintf(stderr,
                "cfk-ros2-client: error: no cfk controller subscribes to rt/%s/robot_%d/%s/target within %.0f s "
                "(is its config's cell.dds.targets \"dds\"?)\n",
                ns, robot, arms[i].name, timeout);
        return 1;
      }
      dds_sleepfor(DDS_MSECS(10));
    }
    if (send_goal(&arms[i]) != 0) return 1;
  }
  const dds_time_t sent = dds_time();

  struct joint_set sets[MAX_JOINT_SETS];
  int num_sets = 0, joint_samples = 0, reached = 0;
  memset(sets, 0, sizeof sets);
  dds_time_t heard = dds_time(); /* the last status read */
  int silent = 0;
  while (seconds_since(t0) <= timeout && (reached < num_arms || num_sets < num_arms)) {
    /* A controller that stopped publishing (ended, killed) will not say more: 5 s of silence ends the wait. */
    if (seconds_since(heard) > 5.0) {
      silent = 1;
      break;
    }
    for (int i = 0; i < num_arms; ++i) {
      void* samples[1] = {NULL};
      dds_sample_info_t info[1];
      while (dds_take(arms[i].reader, samples, info, 1, 1) > 0) {
        const cfk_msgs_msg_dds__ArmStatus_* s = samples[0];
        if (info[0].valid_data) {
          struct arm* a = &arms[i];
          ++a->statuses;
          heard = dds_time();
          /* The status of the goal being followed (cfk numbers the targets it takes 1, 2, ...) at it. */
          const int at_goal = s->target_sequence == (uint8_t)(a->goal + 1) && s->target_live && s->has_goal &&
                              s->goal_distance < tolerance && s->goal_angle < 0.05;
          if (!a->reached) { /* kept: the status that said it, once reached */
            a->last = *s;
            a->last.arm = a->last.planner = a->last.fault = a->last.header.frame_id = NULL; /* the loan's */
            snprintf(a->planner, sizeof a->planner, "%s", s->planner ? s->planner : "");
            snprintf(a->fault, sizeof a->fault, "%s", s->fault ? s->fault : "");
            snprintf(a->status_arm, sizeof a->status_arm, "%s", s->arm ? s->arm : "");
          }
          if (!a->reached && at_goal && a->goal + 1 < a->goals) {
            printf("cfk-ros2-client: %s at target %d after %.2f s (%.1f mm)\n", a->name, a->goal + 1,
                   seconds_since(sent), 1e3 * s->goal_distance);
            ++a->goal;
            if (send_goal(a) != 0) return 1;
          } else if (!a->reached && at_goal) {
            a->reached = 1;
            a->reached_after_s = 1e-9 * (double)(dds_time() - sent);
            ++reached;
            printf("cfk-ros2-client: %s at its last target after %.2f s (status: %s, %.1f mm, %.3f rad)\n", a->name,
                   a->reached_after_s, a->planner, 1e3 * s->goal_distance, s->goal_angle);
          }
        }
        dds_return_loan(arms[i].reader, samples, 1);
        samples[0] = NULL;
      }
    }
    void* samples[1] = {NULL};
    dds_sample_info_t info[1];
    while (dds_take(joint_reader, samples, info, 1, 1) > 0) {
      const sensor_msgs_msg_dds__JointState_* j = samples[0];
      if (info[0].valid_data && j->name._length >= 1) {
        ++joint_samples;
        int k = 0;
        while (k < num_sets && strcmp(sets[k].first, j->name._buffer[0]) != 0) ++k;
        if (k < MAX_JOINT_SETS) {
          struct joint_set* set = &sets[k];
          if (k == num_sets) ++num_sets;
          snprintf(set->first, sizeof set->first, "%s", j->name._buffer[0]);
          set->count = j->name._length < JOINTS ? (int)j->name._length : JOINTS;
          for (int q = 0; q < set->count; ++q) {
            snprintf(set->names[q], MAX_NAME, "%s", j->name._buffer[q]);
            set->position[q] = q < (int)j->position._length ? j->position._buffer[q] : NAN;
          }
        }
      }
      dds_return_loan(joint_reader, samples, 1);
      samples[0] = NULL;
    }
    dds_sleepfor(DDS_MSECS(5));
  }

  for (int k = 0; k < num_sets; ++k) {
    printf("cfk-ros2-client: joint_states:");
    for (int q = 0; q < sets[k].count; ++q) printf(" %s %.3f", sets[k].names[q], sets[k].position[q]);
    printf("\n");
  }
  if (summary) {
    FILE* f = fopen(summary, "w");
    if (!f) {
      fprintf(stderr, "cfk-ros2-client: error: cannot write %s\n", summary);
      return 1;
    }
    fprintf(f, "{\"robot\": %d, \"namespace\": \"%s\", \"joint_state_samples\": %d, \"arms\": [", robot, ns,
            joint_samples);
    for (int i = 0; i < num_arms; ++i) {
      const struct arm* a = &arms[i];
      fprintf(f,
              "%s{\"arm\": \"%s\", \"goals\": %d, \"target\": [%.9g, %.9g, %.9g, %.9g, %.9g, %.9g, %.9g], \"statuses\": %d, "
              "\"reached\": %s, \"reached_after_s\": %.3f, \"planner\": \"%s\", \"fault\": \"%s\", "
              "\"target_live\": %s, \"target_sequence\": %u, \"goal_distance_m\": %.6f, \"goal_angle_rad\": %.6f, "
              "\"has_clearance\": %s, \"clearance_m\": %.6f, \"status_arm\": \"%s\", \"status_robot\": %u}",
              i ? ", " : "", a->name, a->goals, a->pose[a->goal][0], a->pose[a->goal][1], a->pose[a->goal][2],
              a->pose[a->goal][3], a->pose[a->goal][4], a->pose[a->goal][5], a->pose[a->goal][6],
              a->statuses, a->reached ? "true" : "false", a->reached_after_s, a->planner, a->fault,
              a->last.target_live ? "true" : "false", (unsigned)a->last.target_sequence, a->last.goal_distance,
              a->last.goal_angle, a->last.has_clearance ? "true" : "false", a->last.clearance,
              a->status_arm, (unsigned)a->last.robot);
    }
    fprintf(f, "], \"joint_states\": [");
    for (int k = 0; k < num_sets; ++k) {
      fprintf(f, "%s{\"name\": [", k ? ", " : "");
      for (int q = 0; q < sets[k].count; ++q) fprintf(f, "%s\"%s\"", q ? ", " : "", sets[k].names[q]);
      fprintf(f, "], \"position\": [");
      for (int q = 0; q < sets[k].count; ++q) fprintf(f, "%s%.6f", q ? ", " : "", sets[k].position[q]);
      fprintf(f, "]}");
    }
    fprintf(f, "]}\n");
    fclose(f);
  }
  dds_delete_qos(qos);
  dds_delete_qos(joint_qos);
  dds_delete(participant);
  for (int i = 0; i < num_arms; ++i) {
    if (!arms[i].reached) {
      fprintf(stderr,
              "cfk-ros2-client: error: %s did not reach its target %d of %d %s (%d statuses read; the last: %s, "
              "target %u, %.1f mm, %.3f rad)\n",
              arms[i].name, arms[i].goal + 1, arms[i].goals,
              silent ? "before its controller went silent (5 s)" : "within the timeout", arms[i].statuses,
              arms[i].planner, (unsigned)arms[i].last.target_sequence, 1e3 * arms[i].last.goal_distance,
              arms[i].last.goal_angle);
      return 1;
    }
  }
  if (num_sets < num_arms) {
    fprintf(stderr, "cfk-ros2-client: error: joint states of %d arms read, %d expected\n", num_sets, num_arms);
    return 1;
  }
  return 0;
}
