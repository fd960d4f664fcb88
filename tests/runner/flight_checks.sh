# Helpers the real-time flight tests share (sourced, not run): reading a flight's run directory.

# json_bool KEY FILE: the first "KEY": true|false in FILE.
json_bool() { grep -o "\"$1\": [a-z]*" "$2" | head -1 | awk '{print $2}'; }

# restarts STATS NODE: how often procman respawned NODE, from a run's process_stats.json.
restarts() { grep -o "{\"name\": \"$2\"[^}]*" "$1" | grep -o '"restarts": [0-9]*' | awk '{print $2}'; }
