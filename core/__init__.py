"""What every app uses: roles, API tokens, request bodies, API errors, the cache, the log-in lock-out."""
