<routes><vehicle id="v" depart="0"/></routes>
