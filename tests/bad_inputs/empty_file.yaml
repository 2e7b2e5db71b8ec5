# BAD: the file holds no document at all (only this comment).
