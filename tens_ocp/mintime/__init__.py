"""mintime"""
