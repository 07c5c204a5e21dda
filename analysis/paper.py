"""The paper's published numbers that REPORT.md sets beside ours, copied from its text.

Tables 2, 3, 5 and 6 are images in the paper's text and give no numbers here; Figure 3 is
described only in words (300 episodes, four seeds, stable convergence).
"""

# Section 5.4, the sentence after Table 1: total cost improvement of HeuRAL-MATE over the
# brute-force optimal baseline and over FIFO.
HEADLINE_PCT = {"bruteforce": 8.58, "fifo": 10.74}

# Table 1, cost (x 10^3), LA 5, 10 robots, 505 tasks. One row per (training dataset, test set,
# list i): agent mean, agent std, bruteforce, fifo with charging, then the same without.
TABLE1 = (
    ("gauss", "similar", 0, 28.81, 0.08, 29.18, 32.69, 24.36, 0.29, 27.01, 27.63),
    ("gauss", "similar", 1, 28.98, 0.24, 30.91, 31.40, 25.83, 0.14, 26.83, 27.88),
    ("gauss", "similar", 2, 28.61, 0.35, 30.92, 31.36, 26.41, 0.22, 28.38, 28.77),
    ("gauss", "similar", 3, 28.32, 0.25, 29.21, 31.69, 24.80, 0.44, 26.70, 27.92),
    ("gauss", "similar", 4, 28.62, 0.23, 29.82, 31.69, 26.73, 0.59, 28.03, 28.48),
    ("gauss", "moderately_different", 0, 28.44, 0.62, 29.22, 31.19, 25.29, 0.09, 27.29, 27.36),
    ("gauss", "moderately_different", 1, 29.99, 0.82, 31.20, 31.74, 25.81, 1.01, 26.39, 28.38),
    ("gauss", "moderately_different", 2, 30.32, 0.57, 31.37, 31.99, 26.79, 0.50, 27.55, 29.51),
    ("gauss", "moderately_different", 3, 28.79, 0.48, 31.11, 31.61, 24.79, 0.05, 26.43, 26.98),
    ("gauss", "moderately_different", 4, 29.57, 0.18, 32.40, 33.67, 26.50, 0.17, 27.28, 29.27),
    ("gauss", "totally_different", 0, 29.01, 0.45, 30.34, 31.74, 25.78, 0.20, 27.79, 28.30),
    ("gauss", "totally_different", 1, 29.04, 0.46, 30.87, 32.75, 26.65, 0.11, 27.75, 28.63),
    ("gauss", "totally_different", 2, 31.02, 2.02, 31.72, 33.56, 27.31, 0.05, 28.81, 29.93),
    ("gauss", "totally_different", 3, 29.18, 0.93, 31.48, 33.02, 25.84, 0.32, 26.27, 27.89),
    ("gauss", "totally_different", 4, 29.02, 2.04, 28.95, 33.30, 27.57, 0.34, 29.02, 29.17),
    ("uniform", "similar", 0, 29.90, 1.18, 30.29, 33.21, 27.41, 0.07, 28.81, 29.93),
    ("uniform", "similar", 1, 28.81, 0.76, 31.55, 31.80, 25.62, 0.33, 26.27, 27.89),
    ("uniform", "similar", 2, 29.70, 1.08, 32.12, 33.19, 26.73, 0.03, 29.02, 29.17),
    ("uniform", "similar", 3, 29.57, 0.83, 31.34, 33.19, 26.53, 0.75, 28.65, 27.88),
    ("uniform", "similar", 4, 28.07, 0.91, 30.40, 31.97, 26.53, 0.01, 27.50, 27.58),
    ("uniform", "different", 0, 28.87, 0.14, 27.96, 31.77, 25.11, 0.14, 27.01, 27.63),
    ("uniform", "different", 1, 30.13, 0.85, 30.70, 31.61, 25.98, 0.17, 26.83, 27.88),
    ("uniform", "different", 2, 28.65, 0.15, 31.68, 32.06, 24.84, 2.20, 28.38, 28.77),
    ("uniform", "different", 3, 28.02, 0.28, 30.91, 31.40, 25.46, 0.20, 26.70, 27.92),
    ("uniform", "different", 4, 30.26, 0.79, 31.39, 33.23, 26.50, 0.16, 25.63, 27.88),
)

# Table 1, last row: average run time per task (s/task), by charging and policy.
TABLE1_S_PER_TASK = {
    True: {"ppo": 0.17, "bruteforce": 0.88, "fifo": 0.15},
    False: {"ppo": 0.14, "bruteforce": 0.79, "fifo": 0.13},
}

# Table 4, cost (x 10^3), gauss, charging, LA 5, the 20-robot agent on 15 robots, 505 tasks;
# one row per list: agent, bruteforce, fifo. The text places these rows between the captions
# of Tables 4 and 5; they are read as Table 4's because their size (below Table 1's 28-29 for
# 10 robots) fits 15 robots on 505 tasks, not 10 robots on 255 tasks.
TABLE4 = (
    (24.05, 25.20, 26.19),
    (24.01, 24.53, 26.00),
    (23.44, 24.95, 26.44),
    (24.78, 25.61, 26.79),
    (24.32, 25.32, 26.17),
)
